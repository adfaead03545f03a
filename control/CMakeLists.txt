# trms_control: Riccati solver, RH-LQR, baseline, closed loop, metrics, tuning.
file(GLOB TRMS_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(trms_control ${TRMS_CONTROL_SOURCES})
target_include_directories(trms_control PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(trms_control
  PUBLIC trms_identify Eigen3::Eigen
  PRIVATE trms_core_internal ${TRMS_YAML_TARGET} nlohmann_json::nlohmann_json Threads::Threads LAPACK::LAPACK trms_warnings)
trms_precompile(trms_control Eigen/Dense)
if(MPI_CXX_FOUND)
  target_link_libraries(trms_control PUBLIC MPI::MPI_CXX)
  target_compile_definitions(trms_control PUBLIC TRMS_HAVE_MPI=1)
endif()
# Unity units (cmake/TrmsPch.cmake); the CARE stage instantiations and the
# estimator's Jets (15 s) on their own.
file(GLOB _care_stages ${CMAKE_CURRENT_SOURCE_DIR}/src/care_stages_*.cc)
trms_unity(trms_control 5 SKIP ${_care_stages} ${CMAKE_CURRENT_SOURCE_DIR}/src/estimator.cc)
