// Reports of `trms identify`: REPORT.json, the text summary, the plots.
//
// REPORT.json (nlohmann_json; never NaN: an undefined number is null and the
// reason is a flag or a message next to it):
//   status                 "ok" | "failed"; message (why it failed)
//   parameters.<name>      {estimate, initial, unit, free, identifiable,
//                           std_error, ci95: [lo, hi], relative_std_error,
//                           lower, upper, at_bound, auto_fixed}
//                          fixed parameters: std_error 0, ci95 [v, v]
//                          (held, not estimated); unidentifiable ones:
//                          std_error null, ci95 null, identifiable false
//   free_parameters        names, the order of the matrices below
//   covariance, correlation  free x free (rows of unidentifiable ones null)
//   covariance_info        {algorithm, conditional_on, residual_variance, dof}
//   singular_values        descending, of the scaled reduced Jacobian (fit.h)
//   null_directions        [{singular_value, relative_std, parameters:
//                            {name: component}, suggest_fix}]
//   unidentifiable, auto_fixed   names
//   fit_percent.<log>.<channel>, rmse.<log>.<channel>   free-run validation
//   logs.<log>             {role: train|validate, rows, duration, channels,
//                           noise_sigma.<channel> {value, estimated}, x0,
//                           x0_source, segments, max_continuity_defect,
//                           residual_rms.<channel>, simulation}
//   residual_tests.<log>.<channel>   training logs: {samples, band (99 % per
//                          lag, 2.58/sqrt N), band_simultaneous (the verdict's),
//                          autocorrelation {defined, lags, values, max_abs,
//                          max_lag, lags_outside, pass}, cross_correlation.<input>
//                          {same}, pass} (residual_analysis.h)
//   residual_summary       {missed_channels, max_lag, residuals, message}
//   offsets.<log>.<channel>  encoder offsets (`fit_offsets`, offsets.h) of the
//                          training logs: {value, std_error (null when not
//                          determined), determined, unit: "rad"}; {} without
//                          offsets; held-out logs: not estimated
//   speed_scale.<channel>  only with `fit_speed_scale` (speed_scale.h): {value,
//                          std (null when not determined), determined, start,
//                          unit}: rad/s = value x the logged rotor speed;
//                          speed_scale.init_search {candidates, criterion,
//                          seconds, coupling.<channel> {used, windows, scale,
//                          relative_std (null, with why, when the logs do
//                          not give it)}} with `init` auto
//   solver                 {iterations, termination, message, seconds,
//                           initial_cost, final_cost, rounds, linear_solver,
//                           residuals, parameters}
//   options, warnings
// <log> is the log's file base name (as given by the caller).
#pragma once

#include <string>
#include <vector>

#include "trms/identify.h"

namespace trms {

// What the report says about how it was made (echoed in REPORT.json).
struct ReportContext {
  std::string params_path;
  std::vector<std::string> train_paths;     // same order as the training logs
  std::vector<std::string> validate_paths;  // same order as the held-out logs
};

std::string IdentifyReportJson(const IdentifyResult& result, const IdentifyOptions& options,
                               const std::vector<IdentifyLog>& train,
                               const std::vector<IdentifyLog>& validate,
                               const ReportContext& context);

// The human summary (stdout): parameter table with standard errors and
// intervals (unidentifiable ones marked "not determined", no interval),
// near-null directions with the suggestion, validation table, warnings.
// The residual tests' one-line verdict: which channels the model misses.
std::string ResidualSummary(const IdentifyResult& result);

std::string IdentifyReportText(const IdentifyResult& result, const IdentifyOptions& options);

// The line IdentifyReportText adds after a failed fit whose continuation
// retry ran (ContinuationRetry::tried: angles-only logs from a parameter
// file): the flags that reached the optimum from x / 5 on both angles-only
// realisations measured, where the retry did on one (docs/identify.md
// "Measured in session 21").
std::string AnglesOnlyFarStartHint();

// Per log (training and held-out): <dir>/<log>_fit.csv (t, inputs, and per
// scored channel the measurement, the free run <ch>_sim (empty after a
// divergence) and the k-step prediction <ch>_pred) and <dir>/<log>_fit.png,
// one panel per channel (measured vs free run vs prediction) and one for the
// inputs. Returns the PNG
// paths. Throws InputError when gnuplot fails.
std::vector<std::string> WriteIdentifyPlots(const IdentifyResult& result,
                                            const std::vector<IdentifyLog>& train,
                                            const std::vector<IdentifyLog>& validate,
                                            const std::string& dir);

}  // namespace trms
