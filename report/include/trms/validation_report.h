// Rendering of a tracking validation (`trms validate`, control's
// RunValidation): report.json, report.md, the traces and the plots. The keys
// of report.json and the metric names are those of tracking_validation.h.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "trms/recorded_validation.h"
#include "trms/tracking_validation.h"

namespace trms {

nlohmann::json ValidationReportToJson(const ValidationReport& report);

// report.json's "recorded" section: the log (source, origin, rows, times),
// "metrics" (the log's), "simulated" (the prediction's), "gap" (recorded -
// simulated), each metric -> channel -> value (null when undefined), the
// log's verdict and its threshold failures, and the unchecked thresholds.
nlohmann::json RecordedValidationToJson(const RecordedValidation& recorded);

// Writes report.json, report.md, traces_<scenario>_<controller>.csv and the
// plots (when gnuplot is available) into `out_dir` (created); every file
// atomically. With `recorded` (trms validate --recorded) also its section of
// report.json and report.md, traces_<scenario>_recorded.csv and the plot
// <scenario>_recorded.png (recorded vs simulated vs reference). Returns the
// files written.
std::vector<std::string> WriteValidationOutputs(const ValidationReport& report,
                                                const std::string& out_dir, bool plots = true,
                                                const RecordedValidation* recorded = nullptr);

}  // namespace trms
