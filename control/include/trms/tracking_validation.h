// Tracking validation (`trms validate`): each scenario in closed loop with the
// controller under test and, side by side, the hover-LQR baseline with the
// same bounds (and, when the tested rh_lqr uses `reference_mode: trajectory`,
// the same file in the paper's mode as `rh_lqr_paper`); metrics per channel over the whole run and after the
// scenario's transient; a pass/fail verdict from the scenario's thresholds;
// optionally a Monte-Carlo over plants drawn from an identification's
// uncertainty. The outputs (report.json, traces, plots, report.md) are
// rendered from ValidationReport by trms_report (trms/validation_report.h).
//
// Verdict. A run passes when the closed loop succeeded (no CVODE failure, no
// divergence) and every threshold `metric.channel <= bound` of the scenario
// holds for it. The scenario's verdict is the controller under test's; the
// baseline's is reported for comparison. With --monte-carlo the pass rate
// over the drawn plants is reported; the verdict stays the nominal plant's.
//
// Metric names (thresholds and report keys): rmse, iae, ise, itae,
// max_abs_error on channels alpha_v, alpha_h; effort, share_on_bound on
// channels tau_m, tau_t; each also with the suffix _after_transient. Event
// counts on channel `total`: rescales, saturations, singular_f,
// care_fallbacks. step_time on channels median, p99, max [s].
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "trms/closed_loop.h"
#include "trms/controller_config.h"
#include "trms/metrics.h"
#include "trms/plant_sampler.h"
#include "trms/scenario.h"

namespace trms {

// The metric names of the header comment, by kind (report keys too).
inline constexpr const char* kErrorMetricNames[] = {"rmse", "iae", "ise", "itae", "max_abs_error"};
inline constexpr const char* kInputMetricNames[] = {"effort", "share_on_bound"};
inline constexpr const char* kCountMetricNames[] = {"rescales", "saturations", "singular_f",
                                                    "care_fallbacks"};
inline constexpr const char* kAfterTransientSuffix = "_after_transient";
// The report name of the tested rh_lqr run in `reference_mode: paper`.
inline constexpr const char* kPaperControllerName = "rh_lqr_paper";
// The report name of the tested controller without its estimator, on the full
// state (beside a controller with an estimator on a scenario with a
// `measurement`): what the estimator costs.
inline constexpr const char* kFullStateControllerName = "rh_lqr_full_state";

struct ValidationOptions {
  std::optional<Parameters> plant;   // --plant: overrides every scenario's plant
  std::string plant_source;          // its file, for the report
  int monte_carlo = 0;               // plants drawn per scenario
  std::optional<PlantDistribution> distribution;  // required when monte_carlo > 0
  uint64_t seed = 1;
  int threads = 0;                   // 0: all cores
  ClosedLoopOptions closed_loop;
  bool keep_monte_carlo_traces = false;
  // The baseline's weights (delta, Q, R, rcond_min; type forced to lqr_hover,
  // input bounds forced to the tested controller's). Absent: the tested
  // controller's own file. `trms pipeline` passes the start controller, so a
  // tuned controller is compared with the baseline the user started from, not
  // with a hover LQR on weights tuned for the adaptive controller.
  std::optional<ControllerConfig> baseline;
  std::string baseline_source;
  // The state estimator the tested controller runs on every scenario with a
  // `measurement` (replacing the controller file's own, if any); scenarios
  // without one run the controller as its file says. `trms pipeline` passes
  // one so a tuned full-state controller meets an encoder-only scenario with
  // an estimator, as it would on the rig. Absent: the file's own estimator.
  std::optional<EstimatorConfig> estimator;
  std::string estimator_source;
  bool IsValid(std::string* why) const;
};

// One controller on one scenario on one plant.
struct RunSummary {
  std::string controller;
  ClosedLoopStatus status = ClosedLoopStatus::kSuccess;
  std::string failure;        // the cause when status != success
  double failure_time = 0;
  TrackingMetrics metrics;    // e = w - y on (alpha_v, alpha_h); u = (tau_m, tau_t)
  EventCounts counts;
  Eigen::Vector2d R_low = Eigen::Vector2d::Zero(), R_high = Eigen::Vector2d::Zero();
  StepTimeSummary step_times;
  double wall_time_s = 0;
  bool passed = false;
  std::vector<std::string> threshold_failures;  // "rmse_after_transient.alpha_v = 0.07 > 0.05"
  // With a state estimator: RMSE of x^ vs the plant's state per state after
  // the transient (report key estimation_rmse).
  bool has_estimate = false;
  StateVector estimation_rmse = StateVector::Zero();
};

// Value of a named metric (see the header comment), or nullopt when the
// name or the channel is unknown. NaN when the run has no such value (e.g. a
// failed run).
std::optional<double> MetricValue(const RunSummary& run, const std::string& metric,
                                  const std::string& channel);

// Throws InputError (naming the threshold's file:line) for a threshold whose
// metric or channel MetricValue does not know.
void CheckThresholdNames(const Scenario& scenario);

// Summary of one closed-loop result against a scenario's thresholds.
RunSummary SummarizeRun(const Scenario& scenario, const ControllerConfig& config,
                        const ClosedLoopResult& result);

struct MonteCarloSummary {
  int runs = 0;
  int failures = 0;
  int passed = 0;
  std::vector<std::string> failure_causes;  // one line per failed plant
  // metric -> channel -> distribution over the successful runs.
  std::map<std::string, std::map<std::string, DistributionSummary>> metrics;
  // Output envelope over successful runs, per sample of the nominal time grid.
  std::vector<double> t;
  std::vector<OutputVector> y_min, y_max;
};

struct ControllerValidation {
  ClosedLoopResult traces;  // nominal plant
  RunSummary run;
  std::optional<MonteCarloSummary> monte_carlo;
};

struct ScenarioValidation {
  Scenario scenario;
  std::string plant_source;  // "model", the scenario's plant file, or --plant
  ControllerValidation tested;    // the controller of the controller file
  // The same rh_lqr file with `reference_mode: paper` (the seed paper's
  // algorithm, docs/model.md), reported as `rh_lqr_paper` beside the tested
  // controller when that runs another reference mode; nominal plant only (no
  // Monte-Carlo); not part of the verdict. Empty (run.controller "") otherwise.
  ControllerValidation paper;
  // The tested controller without its estimator (`estimator` none: the full
  // state), as `rh_lqr_full_state`, when the tested one has an estimator and
  // the scenario a `measurement`; nominal plant only; not part of the
  // verdict. Empty (run.controller "") otherwise.
  ControllerValidation full_state;
  ControllerValidation baseline;  // lqr_hover with the same bounds
  bool passed = false;
};

struct ValidationReport {
  std::string model_source, controller_source;
  ControllerConfig config;
  std::vector<ScenarioValidation> scenarios;
  bool all_passed = false;
  // Non-empty when the baseline could not be built (its CARE at hover has no
  // stabilising solution): no baseline runs, and the verdict is FAIL.
  std::string baseline_failure;
  double wall_time_s = 0;
  int threads = 1;
  ValidationOptions options;
};

// Progress: called after each finished closed-loop run (done, total).
using ValidationProgress = std::function<void(int done, int total)>;

ValidationReport RunValidation(const Parameters& model, const ControllerConfig& config,
                               const std::vector<Scenario>& scenarios,
                               const ValidationOptions& options,
                               const ValidationProgress& progress = ValidationProgress());

}  // namespace trms
