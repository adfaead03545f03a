# trms_identify: model, parameters, logs, excitation, simulator, and the fit.
file(GLOB TRMS_IDENTIFY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(trms_identify ${TRMS_IDENTIFY_SOURCES})
target_include_directories(trms_identify PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(trms_identify
  PUBLIC trms_core Eigen3::Eigen Ceres::ceres
  PRIVATE trms_core_internal ${TRMS_YAML_TARGET} nlohmann_json::nlohmann_json
          SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense
          Threads::Threads PkgConfig::MATIO trms_warnings)
# solver_logging.cc sets glog's threshold: glog is Ceres' (its config finds it).
if(TARGET glog::glog)
  target_link_libraries(trms_identify PRIVATE glog::glog)
endif()
trms_precompile(trms_identify Eigen/Dense ceres/jet.h)
# Unity units (cmake/TrmsPch.cmake); the fit and the offsets (12-20 s, ~1 GB each) on their own.
trms_unity(trms_identify 5 SKIP ${CMAKE_CURRENT_SOURCE_DIR}/src/fit.cc ${CMAKE_CURRENT_SOURCE_DIR}/src/offsets.cc)
