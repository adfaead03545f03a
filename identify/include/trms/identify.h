// `trms identify` as a library call: the fit (fit.h), the optional automatic
// fixing of unidentifiable parameters, and the validation (validation.h) on the
// training logs and on held-out logs.
//
//  * --auto-fix: after a converged fit with near-null directions (or
//    parameters whose relative standard error exceeds the threshold), the
//    suggested parameter of each near-null direction (else the worst
//    parameter) is fixed at its starting value (the nominal value the user
//    gave in INIT.yaml) and the fit is repeated from the previous estimate,
//    at most max_auto_fix_rounds times.
//  * Training logs are simulated from the fit's state at t_0 (segment 0).
//  * A held-out log's initial state is estimated with the fitted parameters
//    fixed: a least-squares fit of x0 alone on its first x0_window_seconds
//    (EstimateInitialState in fit.h). The free run then uses no other
//    measurement of that log.
//  * Every log also gets the k-step prediction (validation.h) with the
//    horizon prediction_horizon_seconds. A free run that diverges (validation.h
//    defines when) is reported as diverged, with the time, and scored by its
//    k-step prediction only: with an open-loop-unstable beam logged in closed
//    loop a free run diverges even for the true model. Neither makes the
//    identification fail.
//  * --init auto (initial_estimate.h): the start of every free constant is
//    computed from the training logs (equation error), the fit starts there;
//    --auto-fix then holds a parameter at that computed start. --init params
//    (the default): the parameter file's values are the start.
//  * fit.fit_speed_scale (speed_scale.h): with --init auto the scales' start
//    comes from SearchSpeedScale, else fit.speed_scale_start. Every log,
//    training and held-out, is validated (free run, x0 fit, k-step
//    prediction, residual tests) with its rotor-speed columns times the
//    fitted scales, i.e. in rad/s (a given noise level of those channels
//    scaled alike).
//  * Residual tests (residual_analysis.h) on every training log, of the
//    output errors y - y_hat of the converged fit (the fitted segments, the
//    output-error residuals the fit minimised): missed_channels lists the
//    channels that fail on some log (the model misses their dynamics).
#pragma once

#include <string>
#include <vector>

#include "trms/fit.h"
#include "trms/initial_estimate.h"
#include "trms/residual_analysis.h"
#include "trms/speed_scale.h"
#include "trms/validation.h"

namespace trms {

struct IdentifyLog {
  std::string name;  // report key (unique)
  Log log;
};

inline SimulatorOptions ValidationSimulatorOptions() {
  SimulatorOptions s;
  s.rtol = 1e-7;
  s.atol = 1e-9;
  return s;
}

// Where the fit starts: the parameter file (INIT.yaml), or the logs.
enum class InitKind { kParams, kAuto };
const char* InitKindName(InitKind k);     // "params", "auto"
InitKind ParseInitKind(const std::string& name);  // throws InputError naming `init`

struct IdentifyOptions {
  FitOptions fit;
  InitKind init = InitKind::kParams;
  InitialEstimateOptions init_options;  // --init auto
  // --init auto: smoothing width chosen by Identify (0.04 s, then 0.1 s when
  // that fit fails, leaves s^2 > 1.2 or flagged residuals; KeepRetry chooses
  // the result); false: init_options.smoothing_sigma as given.
  bool init_smoothing_auto = true;
  // `init` auto: the fits run the continuation (FitOptions::
  // loose_continuity_ratio) at kAutoLooseContinuity when fit.
  // loose_continuity_ratio is 0; false: fit.loose_continuity_ratio as given
  // (0: none). EffectiveFitOptions applies it. `init` params with no rotor
  // speed in any training log: a fit that fails, leaves s^2 above 1.2 or
  // residuals the tests flag is repeated with the continuation at
  // kAutoLooseContinuity, and KeepRetry chooses the result
  // (IdentifyResult::continuation_retry).
  bool loose_continuity_auto = true;
  bool auto_fix = false;
  int max_auto_fix_rounds = 3;
  double x0_window_seconds = 2.0;  // held-out logs: x0 fitted on this first part [s]
  double prediction_horizon_seconds = 1.0;  // k-step prediction: restart every S s
  ResidualTestOptions residual;
  bool validate_training = true;   // free-run scores on the training logs
  // The free runs. rtol 1e-7 keeps the integration error (~1e-7 relative)
  // far below any noise level while halving CVODE's work against 1e-8.
  SimulatorOptions simulator = ValidationSimulatorOptions();
  bool IsValid(std::string* why) const;
};

// `init` auto's continuity ratio of the continuation's early stages
// (loose_continuity_auto). Measured (docs/identify.md "The continuation as
// init auto's default"): from the computed start it reaches the optimum of a
// fit from the truth on every log set measured, where the stiff continuity
// alone stopped at a local minimum on two 6 s logs (s^2 1.004 against the
// truth's 0.884); a ratio of 1 stops short of it on 2 x 20 s logs.
inline constexpr double kAutoLooseContinuity = 0.1;

// Which of a fit and its retry on the same logs is the result (Identify's
// two: the wider smoothing under `init` auto, init_smoothing_auto; the
// continuation under `init` params, loose_continuity_auto): true for the
// retry. The converged one of lower cost; when neither converged, the lower
// (its message, raise the iteration limit, is the one that helps); and the
// retry whenever it ended below half the first fit's cost, converged or not:
// a converged fit that far above is a local minimum, and its standard errors
// would vouch for wrong constants (docs/identify.md "Angles-only logs from a
// parameter file": from x / 5 a stiff fit converged at cost 280492, s^2 35,
// kum reported determined 14 sigma off the truth, where the retry reached the
// iteration limit at 4514, or with 3000 iterations a stage at 4195.2, the
// truth's optimum being 4194.7).
bool KeepRetry(const FitResult& first, const FitResult& retry);

// Whether some log measures a rotor speed (omega_m or omega_t among the
// fitted channels, FitOptions::use_channel).
bool AnyRotorSpeedLogged(const std::vector<FitLog>& logs, const FitOptions& options);

// The fit options the fits of Identify run with: options.fit, the
// continuation's ratio set by loose_continuity_auto under `init` auto. A
// caller whose fit.continuity_sigma_ratio is already >= kAutoLooseContinuity
// (only the C++ API can set it) gets no continuation: there is nothing
// looser to start from, and a ratio below the last stage's would be invalid
// (LooseContinuityRatioValid). The report's options.loose_continuity_ratio
// is the ratio these options carry.
FitOptions EffectiveFitOptions(const IdentifyOptions& options);

struct FitRound {
  int iterations = 0;
  double final_cost = 0;
  FitStatus status = FitStatus::kFailed;
  std::vector<int> unidentifiable;  // flagged in this round
  std::vector<int> fixed_after;     // parameters --auto-fix fixed after this round
};

struct LogResidualTests {
  std::string name;
  std::vector<ChannelResidualTest> channels;  // the log's fitted channels
};

// --init auto of a voltage model (identify.cc, AnchorAtPitchInertia): the
// fit first held the torque scale at a1's computed start (b2 free), then
// its estimate was rescaled to the file's b2 and the fit proper started there.
struct AnchorFit {
  bool used = false;        // tried (voltage model, --init auto, b2 held, a1 free, no d_v/d_h)
  bool ok = false;          // converged; the fit proper started from its rescaled estimate
  FitStatus status = FitStatus::kFailed;
  int iterations = 0;
  double seconds = 0;
  double scale = 1;         // b2 (file) / b2 (anchored fit): the factor applied to the torque constants
  std::string message;      // why it was not used (not ok)
};

// `init` params on logs without a rotor speed (IdentifyOptions::
// loose_continuity_auto): the stiff fit, and whether it was repeated with
// the continuation and which was kept.
struct ContinuationRetry {
  bool tried = false;           // the stiff fit failed, left s^2 > 1.2 or flagged residuals
  bool kept = false;            // the continuation's fit is the result
  FitStatus stiff_status = FitStatus::kFailed;
  double stiff_cost = 0;        // its final cost
  double stiff_residual_variance = 0;
  int stiff_iterations = 0;
  FitStatus retry_status = FitStatus::kFailed;  // the continuation's fit (when tried)
  double retry_cost = 0;
};

struct IdentifyResult {
  bool ok = false;         // converged and valid (a diverged free run is reported, not a failure)
  std::string message;     // why not ok
  Parameters initial;      // the user's start (INIT.yaml)
  InitKind init = InitKind::kParams;
  InitialEstimate init_estimate;  // --init auto: the start computed from the logs
  // --init auto with fit.fit_speed_scale: the search for the scales' start
  // (speed_scale.h); init_estimate is its regression at the chosen scales.
  bool speed_scale_searched = false;
  SpeedScaleSearch speed_scale_search;
  AnchorFit anchor_fit;    // --init auto of a voltage model
  std::vector<double> init_smoothing_tried;  // --init auto, smoothing chosen: the widths tried [s]
  ContinuationRetry continuation_retry;
  // The continuity ratio of the kept fit's early stages (0: none); the
  // report's options.loose_continuity_ratio.
  double loose_continuity_ratio = 0;
  FitResult fit;           // the last round (fit.start: that round's start)
  std::vector<FitRound> rounds;
  std::vector<int> auto_fixed;  // parameters fixed by --auto-fix (at their start value)
  std::vector<LogValidation> validation;  // training logs first, then held-out ones
  std::vector<LogResidualTests> residual_tests;  // training logs (converged fit)
  std::vector<int> missed_channels;  // channels failing a residual test on some log
  std::vector<std::string> warnings;      // the fit's and the validation's
};

// Throws InputError for bad input (see FitParameters; also a held-out log
// with none of the fitted channels, duplicate names).
IdentifyResult Identify(const std::vector<IdentifyLog>& train,
                        const std::vector<IdentifyLog>& validate, const Parameters& start,
                        const ParameterSpec& spec, const IdentifyOptions& options);

}  // namespace trms
