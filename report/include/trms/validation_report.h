// Rendering of a tracking validation (`trms validate`, control's
// RunValidation): report.json, report.md, the traces and the plots. The keys
// of report.json and the metric names are those of tracking_validation.h.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "trms/tracking_validation.h"

namespace trms {

nlohmann::json ValidationReportToJson(const ValidationReport& report);

// Writes report.json, report.md, traces_<scenario>_<controller>.csv and the
// plots (when gnuplot is available) into `out_dir` (created); every file
// atomically. Returns the files written.
std::vector<std::string> WriteValidationOutputs(const ValidationReport& report,
                                                const std::string& out_dir, bool plots = true);

}  // namespace trms
