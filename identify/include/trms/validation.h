// Validation of a fitted model against logs, as MATLAB's `compare` reports it:
// a free-run simulation (CVODE, simulator.h) of the model from the log's
// initial state on the log's inputs, and per measured channel
//
//   fit % = 100 (1 - ||y - y_sim|| / ||y - mean(y)||)     (NRMSE fit)
//   RMSE  = sqrt(mean((y - y_sim)^2))                      [channel unit]
//
// The simulation is open loop over the whole log: no re-initialisation, no
// measured state enters after t_0.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "trms/log.h"
#include "trms/simulator.h"

namespace trms {

// NRMSE fit in percent; NaN when y is constant (the fit is undefined) or the
// sizes differ / are empty.
double FitPercent(const std::vector<double>& y, const std::vector<double>& y_sim);
// Root-mean-square error; NaN for empty or different sizes.
double Rmse(const std::vector<double>& y, const std::vector<double>& y_sim);

struct ChannelScore {
  int channel = 0;          // state index
  double fit_percent = 0;   // NaN when undefined
  double rmse = 0;          // [unit of the channel]
};

struct LogValidation {
  std::string name;
  bool held_out = false;          // a --validate log (not used in the fit)
  StateVector x0 = StateVector::Zero();
  std::string x0_source;          // "fit" (segment 0 of the fit) or "x0-fit of the first S s"
  SimulationResult simulation;    // the free run (simulation.x shorter on failure)
  std::vector<ChannelScore> scores;
  bool ok() const { return simulation.outcome.ok(); }
};

// Free-run simulation of `log` from x0 with `params` and the scores of the
// channels in `channels` that the log measures.
LogValidation ValidateOnLog(const std::string& name, const Log& log, const Parameters& params,
                            const StateVector& x0, const std::array<bool, kNx>& channels,
                            const SimulatorOptions& options = SimulatorOptions());

}  // namespace trms
