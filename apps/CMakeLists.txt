# The one CLI executable: thin, it parses and calls the libraries.
file(GLOB TRMS_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(trms ${TRMS_APP_SOURCES})
target_link_libraries(trms PRIVATE trms_report trms_control trms_identify CLI11::CLI11
  ${TRMS_YAML_TARGET} nlohmann_json::nlohmann_json trms_warnings)
