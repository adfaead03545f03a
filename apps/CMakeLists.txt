# The one CLI executable: thin, it parses and calls the libraries. The
# subcommands (everything but main.cc) form the static library trms_cli, which
# the Python module (python/) links too, so `trms.identify`, `trms.tune` and
# `trms.validate` run the very code of the subcommands (stages.h).
file(GLOB TRMS_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM TRMS_APP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(trms_cli STATIC ${TRMS_APP_SOURCES})
target_include_directories(trms_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trms_cli PUBLIC trms_report trms_control trms_identify CLI11::CLI11
  ${TRMS_YAML_TARGET} nlohmann_json::nlohmann_json PRIVATE trms_warnings)
trms_precompile(trms_cli CLI/CLI.hpp Eigen/Dense nlohmann/json.hpp)
add_executable(trms ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
target_link_libraries(trms PRIVATE trms_cli trms_warnings)
trms_unity(trms_cli 5)
