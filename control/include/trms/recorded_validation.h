// Validation of a recorded run (`trms validate --recorded`): the tracking
// metrics of a log of the controller running on the rig — references from the
// scenario at the log's times, outputs (alpha_v, alpha_h) and inputs from the
// log — beside the simulated prediction of the same scenario (the tested
// controller's nominal run of RunValidation), and per metric and channel the
// sim-to-real gap
//   gap = recorded - simulated
// (positive: the rig tracks worse, or spends more effort, than predicted).
//
// The metrics are those of tracking_validation.h that a log determines: the
// error metrics (rmse, iae, ise, itae, max_abs_error on alpha_v, alpha_h) and
// the input metrics (effort, share_on_bound on the two inputs), each over the
// whole log and after the scenario's transient. Each is computed on its own
// time grid (the log's, the simulation's). The controller's event counts and
// step times are not in a log: thresholds on them are listed as unchecked.
#pragma once

#include <string>
#include <vector>

#include "trms/log.h"
#include "trms/tracking_validation.h"

namespace trms {

// The log as closed-loop traces: t, u, the states (y = alpha_v, alpha_h) from
// the log, w and d from the scenario at the log's times. Throws InputError
// naming the log when it has no alpha_v or alpha_h column, fewer than two
// rows, or times outside the scenario's [0, duration].
ClosedLoopResult TracesFromLog(const Scenario& scenario, const Log& log);

struct MetricGap {
  std::string metric, channel;  // e.g. rmse_after_transient, alpha_v
  double recorded = 0, simulated = 0;
  double gap = 0;  // recorded - simulated; NaN when either is NaN
};

struct RecordedValidation {
  std::string source;  // the log's file
  LogOrigin origin;
  std::string scenario;          // its name
  ClosedLoopResult traces;       // TracesFromLog
  RunSummary run;                // the log's metrics and threshold verdict
  RunSummary simulated;          // the simulated prediction's
  std::vector<MetricGap> gaps;   // every metric above, in report order
  std::vector<std::string> unchecked_thresholds;  // "rescales.total <= 0 (not in a log)"
  bool passed = false;           // every checked threshold holds for the log
};

// The names of the metrics a log determines, in report order, with their
// channels (input channels named tau_m, tau_t as in MetricValue).
std::vector<std::pair<std::string, std::string>> RecordedMetricNames();

// `simulated` is the tested controller's nominal run on `scenario`.
RecordedValidation ValidateRecorded(const Scenario& scenario, const ControllerConfig& config,
                                    const Log& log, const RunSummary& simulated);

}  // namespace trms
