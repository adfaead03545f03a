// Rendering of a tuning (`trms tune`, control's Tune): TUNE.json and the
// convergence plot.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "trms/tuning.h"

namespace trms {

nlohmann::json TuningResultToJson(const TuningResult& r);

// TUNE.json (when json_path is not empty) and plots_dir/convergence.{csv,png}
// (when plots_dir is not empty and gnuplot is available).
void WriteTuningReport(const TuningResult& r, const std::string& json_path,
                       const std::string& plots_dir);

}  // namespace trms
