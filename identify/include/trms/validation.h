// Validation of a fitted model against logs, as MATLAB's `compare` reports it.
//
// Free run: a simulation (CVODE, simulator.h) of the model from the log's
// initial state on the log's inputs, open loop over the whole log (no
// re-initialisation, no measured state enters after t_0), and per measured
// channel
//
//   fit % = 100 (1 - ||y - y_sim|| / ||y - mean(y)||)     (NRMSE fit)
//   RMSE  = sqrt(mean((y - y_sim)^2))                      [channel unit]
//
// A free run DIVERGES (and then has no fit % or RMSE, only the time) at the
// first sample where
//   * the simulation fails: CVODE error, a non-finite state, or a state
//     outside the model's domain (M not positive definite, ground effect), or
//   * a measured angle (alpha_v, alpha_h) departs from its measurement by more
//     than twice the measured range of that angle over the log
//     (|y_sim - y| > 2 (max y - min y)): the replay has left the experiment
//     (e.g. an open-loop-unstable beam replayed on the inputs of a closed-loop
//     experiment falls to its stop).
//
// k-step prediction (MATLAB's compare(..., kstep) restarted every S seconds):
// the log is cut into windows of S seconds (the horizon); the model is
// restarted at every window start t_w from an estimated state and predicts
// the window [t_w, t_w + S) on the log's inputs. The state at t_w is estimated
// from PAST data only: x(t_w - S) is fitted by least squares (parameters
// fixed, one shooting segment, every channel the log measures weighted by its
// noise level; unmeasured states, e.g. the rates and rotor speeds of an
// angles-only log, are unknowns of that fit like the others) on the samples
// [t_w - S, t_w) and integrated to t_w. The first window starts from the
// log's initial state (the fit's x0 for a training log, the x0 fit on the
// first seconds for a held-out one). Sample t_w + j dt is thus predicted
// j + 1 samples after the last measurement used (1 .. S / dt steps ahead).
// The prediction fit % is the NRMSE fit of the concatenated predictions.
#pragma once

#include <array>
#include <limits>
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
  // The fit % a perfect model would score against this noisy channel,
  // 100 (1 - sigma / std(y)), sigma the noise level the state fits use (given
  // or estimated, with the quantisation): the limit the experiment's noise
  // sets. An estimate: as good as sigma (the median-based estimate is coarse
  // on a quantised channel; measured 1.86 against a true 1.34 mrad on
  // 2048-count encoders with 1 mrad noise, so a model may score above it).
  // k-step prediction scores only; NaN elsewhere.
  double noise_limited_fit_percent = std::numeric_limits<double>::quiet_NaN();
};

// 100 (1 - sigma / std(y)) (std about the mean); NaN when y is constant or sigma is not > 0.
double NoiseLimitedFitPercent(const std::vector<double>& y, double sigma);

// Where and why a free run diverged (see the header comment).
struct Divergence {
  bool diverged = false;
  double at_s = 0;      // log time of the first diverged sample [s]
  std::string reason;
};

// The divergence test of a free run `sim` against `log` (channels: those
// scored). Exposed for tests.
Divergence DetectDivergence(const Log& log, const SimulationResult& sim,
                            const std::array<bool, kNx>& channels);

struct PredictionOptions {
  double horizon_seconds = 1.0;  // S: restart every S seconds, predict S ahead
  int substeps = 1;              // RK4 steps per sample in the state fits
  // Weights of the state fits per channel [unit]; 0: estimated from the log
  // (EstimateNoiseSigma, fit.h).
  std::array<double, kNx> noise_sigma{};
  std::array<double, kNx> quantization{};  // as FitOptions::quantization
  SimulatorOptions simulator;    // the predictions (CVODE)
  bool IsValid(std::string* why) const;
};

struct KStepPrediction {
  bool ok = false;
  std::string message;                 // why not (the window and its failure)
  double horizon_seconds = 0;
  std::vector<size_t> window_starts;   // first sample of each window
  std::vector<StateVector> x;          // predicted state at every sample (ok only)
  std::vector<ChannelScore> scores;
};

// k-step prediction of `log` with `params` (see the header comment); x0: the
// state at t_0 for the first window.
KStepPrediction PredictKStep(const Log& log, const Parameters& params, const StateVector& x0,
                             const std::array<bool, kNx>& channels,
                             const PredictionOptions& options = PredictionOptions());

struct LogValidation {
  std::string name;
  bool held_out = false;          // a --validate log (not used in the fit)
  StateVector x0 = StateVector::Zero();
  std::string x0_source;          // "fit" (segment 0 of the fit) or "x0-fit of the first S s"
  SimulationResult simulation;    // the free run (simulation.x shorter on failure)
  Divergence divergence;          // of the free run; scores are empty when diverged
  std::vector<ChannelScore> scores;
  KStepPrediction prediction;     // filled by Identify (PredictKStep)
  // A held-out log's encoder offsets, fitted with x0 (EstimateInitialState,
  // fit.h) when the fit has fit_offsets; the validation then uses y - offset.
  std::array<bool, kNx> offset_fitted{};
  std::array<double, kNx> offset{};            // [rad]
  std::array<double, kNx> offset_std_error{};  // [rad]; NaN: not determined
  // The free run reached the end of the log without diverging.
  bool ok() const { return simulation.outcome.ok() && !divergence.diverged; }
};

// Free-run simulation of `log` from x0 with `params`, its divergence test and
// the scores of the channels in `channels` that the log measures (none when
// it diverged).
LogValidation ValidateOnLog(const std::string& name, const Log& log, const Parameters& params,
                            const StateVector& x0, const std::array<bool, kNx>& channels,
                            const SimulatorOptions& options = SimulatorOptions());

}  // namespace trms
