# trms_report: the reporting layer. JSON (nlohmann_json), Markdown and text
# summaries and gnuplot figures of identification (fit_report.h), tuning
# (tuning_report.h) and validation (validation_report.h), rendered from the
# typed results that trms_identify and trms_control return. The numerical
# libraries know nothing of these formats.
file(GLOB TRMS_REPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(trms_report ${TRMS_REPORT_SOURCES})
target_include_directories(trms_report PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(trms_report
  PUBLIC trms_control trms_identify nlohmann_json::nlohmann_json
  PRIVATE trms_warnings)
trms_precompile(trms_report Eigen/Core nlohmann/json.hpp)
trms_unity(trms_report 2)
