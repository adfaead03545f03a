# trms_core: the foundation every other part builds on — the error kinds
# (errors.h), atomic file writing and number formatting (io.h), gnuplot plots
# (plot.h) — and, in internal/, the YAML reading helpers that the parameter,
# controller and scenario readers share (yaml-cpp stays out of public headers).
file(GLOB TRMS_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(trms_core ${TRMS_CORE_SOURCES})
target_include_directories(trms_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/internal)
target_link_libraries(trms_core PRIVATE ${TRMS_YAML_TARGET} trms_warnings)

# Internal headers (not installed): linked PRIVATE by the libraries' readers.
add_library(trms_core_internal INTERFACE)
target_include_directories(trms_core_internal INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/internal>)
target_link_libraries(trms_core_internal INTERFACE trms_core ${TRMS_YAML_TARGET})
