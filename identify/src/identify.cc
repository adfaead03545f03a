#include "trms/identify.h"

#include "trms/io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

#include "trms/errors.h"

namespace trms {

namespace {
// An angle whose noise-limited fit % (validation.h) is below this gets a
// warning: its fit % then says more about the experiment than the model.
constexpr double kNoiseLimitWarningPercent = 95.0;
// `init` auto's smoothing widths when left to it [s].
constexpr double kAutoSmoothing[2] = {0.04, 0.1};
// The residual variance above which a fit is retried, by either retry (the
// wider smoothing, the continuation): a fit at the noise has ~1.
constexpr double kRetryResidualVariance = 1.2;

// Whether a fit is worth another try: it failed, left s^2 above
// kRetryResidualVariance or left residuals the tests flag.
bool WorthRetrying(const IdentifyResult& r) {
  return !r.fit.ok() || r.fit.residual_variance > kRetryResidualVariance || !r.missed_channels.empty();
}
// Whether loose_continuity_auto may set the continuation's ratio: asked for,
// none given, and the ratio looser than the last stage's (a caller already at
// or above it has nothing looser to start from).
bool ContinuationLeftToIdentify(const IdentifyOptions& options) {
  return options.loose_continuity_auto && options.fit.loose_continuity_ratio == 0 &&
         kAutoLooseContinuity > options.fit.continuity_sigma_ratio;
}
// Whether the log measures a rotor speed among the fitted channels.
bool LogsRotorSpeed(const Log& log, const FitOptions& options) {
  for (int c : {kOmegaM, kOmegaT}) {
    if (log.measured[c] && options.use_channel[c]) return true;
  }
  return false;
}
bool AnyRotorSpeedLogged(const std::vector<IdentifyLog>& logs, const FitOptions& options) {
  return std::any_of(logs.begin(), logs.end(),
                     [&](const IdentifyLog& l) { return LogsRotorSpeed(l.log, options); });
}
}  // namespace

bool KeepRetry(const FitResult& first, const FitResult& retry) {
  // A cost Ceres never evaluated (-1) or a non-finite one ranks last.
  auto cost = [](const FitResult& f) {
    const double c = f.solver.final_cost;
    return std::isfinite(c) && c >= 0 ? c : std::numeric_limits<double>::infinity();
  };
  const double a = cost(first), b = cost(retry);
  if (b < 0.5 * a) return true;
  if (first.ok() != retry.ok()) return retry.ok();
  return b < a;
}

bool AnyRotorSpeedLogged(const std::vector<FitLog>& logs, const FitOptions& options) {
  return std::any_of(logs.begin(), logs.end(), [&](const FitLog& l) {
    return l.log != nullptr && LogsRotorSpeed(*l.log, options);
  });
}

bool IdentifyOptions::IsValid(std::string* why) const {
  if (!fit.IsValid(why)) return false;
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (max_auto_fix_rounds < 1) return fail("auto-fix rounds must be >= 1");
  if (!(x0_window_seconds > 0 && std::isfinite(x0_window_seconds)))
    return fail("x0 window must be > 0 s");
  if (!residual.IsValid(why)) return false;
  if (!init_options.IsValid(why)) return false;
  if (!(prediction_horizon_seconds > 0 && std::isfinite(prediction_horizon_seconds)))
    return fail("`prediction_horizon` must be > 0 s");
  return simulator.IsValid(why);
}

FitOptions EffectiveFitOptions(const IdentifyOptions& options) {
  FitOptions o = options.fit;
  if (options.init == InitKind::kAuto && ContinuationLeftToIdentify(options)) {
    o.loose_continuity_ratio = kAutoLooseContinuity;
  }
  return o;
}

const char* InitKindName(InitKind k) { return k == InitKind::kAuto ? "auto" : "params"; }

InitKind ParseInitKind(const std::string& name) {
  if (name == "params") return InitKind::kParams;
  if (name == "auto") return InitKind::kAuto;
  throw InputError("`init`: unknown value '" + name + "' (expected auto or params)");
}

namespace {

// The parameters --auto-fix fixes after a round: each near-null direction's
// suggestion, or else the flagged parameter with the largest relative error.
std::vector<int> ToFix(const FitResult& fit) {
  std::set<int> fix;
  for (const NullDirection& nd : fit.null_directions) fix.insert(nd.suggest_fix);
  if (fix.empty() && !fit.unidentifiable.empty()) {
    int worst = fit.unidentifiable.front();
    double worst_rel = -1;
    for (size_t q = 0; q < fit.free.size(); ++q) {
      const int i = fit.free[q];
      if (!fit.IsIdentifiable(i) && !(fit.relative_std_error[q] <= worst_rel)) {
        worst = i;
        worst_rel = fit.relative_std_error[q];
      }
    }
    fix.insert(worst);
  }
  return {fix.begin(), fix.end()};
}

bool AnySpeedScale(const FitOptions& o) {
  for (int c = 0; c < kNx; ++c) {
    if (o.fit_speed_scale[c]) return true;
  }
  return false;
}

// The fitted speed scales (0 where none is fitted: ScaleSpeedColumns leaves
// that column).
std::array<double, kNx> FittedSpeedScales(const FitResult& fit) {
  std::array<double, kNx> s{};
  for (int c = 0; c < kNx; ++c) {
    if (fit.speed_scale_fitted[c] && std::isfinite(fit.speed_scale[c]) && fit.speed_scale[c] > 0)
      s[c] = fit.speed_scale[c];
  }
  return s;
}

// The scales' start of an --auto-fix round: the previous round's fit where it has one.
std::array<double, kNx> ScaleStart(const FitResult& fit, const FitOptions& o) {
  std::array<double, kNx> s = o.speed_scale_start;
  const std::array<double, kNx> fitted = FittedSpeedScales(fit);
  for (int c = 0; c < kNx; ++c) {
    if (fitted[c] > 0) s[c] = fitted[c];
  }
  return s;
}

// --init auto's computed start of a weakly pinned group can be x10-100 off
// the estimate. Such a fit is repeated from its estimate (RefitAtEstimate):
// a second round, which on closed-loop angles-only logs went on from a
// converged 11951 to the optimum 4195 (docs/identify.md "The repeat is a
// second round"). (It was first made because the analysis worked in units of
// the start; it now works in units of the estimate, fit.h "Uncertainty".)
// True when some free constant ended outside [1/2, 2] x its (nonzero) start.
bool FarFromStart(const FitResult& fit) {
  for (int i : fit.free) {
    const double s = std::abs(fit.start[i]), e = std::abs(fit.estimate[i]);
    if (s > 0 && !(e >= 0.5 * s && e <= 2 * s)) return true;
  }
  return false;
}

// Repeats a converged fit from its own estimate (and fitted speed scales). The
// repeat starts at the optimum (it may still creep along a weak direction); the result counts
// both fits' iterations and time, the first one's initial cost and
// termination. Keeps the first fit, with a warning, if the repeat does not
// converge.
FitResult RefitAtEstimate(const std::vector<FitLog>& logs, const FitResult& first,
                          const ParameterSpec& spec, const FitOptions& options) {
  FitOptions o = options;
  o.speed_scale_start = ScaleStart(first, options);
  // From the first fit's segment states: the repeat starts at its optimum.
  FitResult again = FitParameters(logs, first.estimate, spec, o, first.logs);
  if (!again.ok()) {
    FitResult kept = first;
    kept.solver.recentring = Recentring::kRepeatFailed;
    kept.warnings.push_back(
        "the fit ended far from the computed start, and its repeat from the estimate ended " +
        std::string(FitStatusName(again.status)) + ": the first fit is kept");
    return kept;
  }
  again.start = first.start;
  again.solver.recentring = Recentring::kRepeated;
  again.solver.recentring_iterations = again.solver.iterations;
  again.solver.iterations += first.solver.iterations;
  again.solver.seconds += first.solver.seconds;
  again.solver.initial_cost = first.solver.initial_cost;
  // Why the fit stopped is the first fit's (the repeat stops where it starts).
  again.solver.termination = first.solver.termination;
  again.solver.message = first.solver.message;
  return again;
}

// --init auto of a voltage model without a known torque in its logs: the
// motion is invariant under every torque-scale constant x lambda
// (IsTorqueScale), and the file sets the scale by holding b2. The logs tie
// b2 to the other constants only through the gravity's sin part, nearly
// collinear with b1's cos part near a hover, so from a computed start whose
// rows are consistent but off in scale the fit stopped in a local minimum
// (measured on closed-loop encoder logs, docs/identify.md: s^2 66 against
// the truth's 0.79). Holding the scale at a1's computed start instead (b2
// free), the same fit reached the truth's cost; its estimate x b2 (file) /
// b2 (fit) on every torque constant is the same motion at the file's scale,
// and the fit proper starts there.
// On success *rescaled and *states (its segment states and offsets, the same
// motion at the file's scale) are the fit proper's start.
AnchorFit AnchorAtPitchInertia(const std::vector<FitLog>& logs, const Parameters& start,
                               const ParameterSpec& spec, FitOptions* options,
                               Parameters* rescaled, std::vector<LogEstimate>* states) {
  AnchorFit a;
  if (start.structure.input != InputKind::kVoltage || spec.free[kB2] || !spec.free[kA1] ||
      !(start[kB2] > 0)) {
    return a;
  }
  for (const FitLog& l : logs) {
    if (l.log->has_disturbance) return a;  // a known torque sets the scale
  }
  a.used = true;
  ParameterSpec s = spec;
  s.free[kB2] = true;
  s.free[kA1] = false;
  // With a continuation (under `init` auto by default) the anchor is only a
  // start: fitted at the loose continuity alone, the fit proper tightens it
  // (measured in docs/identify.md "The continuation as init auto's default").
  FitOptions o = *options;
  if (o.loose_continuity_ratio > 0) {
    o.continuity_sigma_ratio = o.loose_continuity_ratio;
    o.loose_continuity_ratio = 0;
  }
  const FitResult f = FitParameters(logs, start, s, o);
  a.status = f.status;
  a.iterations = f.solver.iterations;
  a.seconds = f.solver.seconds;
  if (!f.ok()) {
    a.message = "the fit with a1 held ended " + std::string(FitStatusName(f.status));
    return a;
  }
  a.scale = start[kB2] / f.estimate[kB2];
  Parameters p = f.estimate;
  for (int i = 0; i < kNumParameters; ++i) {
    if (IsTorqueScale(i) && p.structure.IsActive(i)) p[i] *= a.scale;
  }
  p[kB2] = start[kB2];  // exactly the file's
  if (!(std::isfinite(a.scale) && a.scale > 0) || !ValidateParameters(p).empty()) {
    a.message = "its rescaled estimate is not a valid parameter set";
    return a;
  }
  a.ok = true;
  *rescaled = p;
  *states = f.logs;
  options->speed_scale_start = ScaleStart(f, *options);  // rotor-speed scales are not torques
  return a;
}

IdentifyResult IdentifyOnce(const std::vector<IdentifyLog>& train,
                            const std::vector<IdentifyLog>& validate, const Parameters& start,
                            const ParameterSpec& spec, const IdentifyOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("identify: " + why);
  std::set<std::string> names;
  for (const auto* set : {&train, &validate}) {
    for (const IdentifyLog& l : *set) {
      if (!names.insert(l.name).second) throw InputError("identify: two logs named " + l.name);
    }
  }
  std::vector<FitLog> fit_logs;
  for (const IdentifyLog& l : train) fit_logs.push_back({l.name, &l.log});
  // Held-out logs must carry at least one fitted channel (checked before the fit).
  for (const IdentifyLog& l : validate) {
    bool any = false;
    for (int c = 0; c < kNx; ++c) any = any || (l.log.measured[c] && options.fit.use_channel[c]);
    if (!any) throw InputError(l.log.source + ": none of the fitted channels is in this log");
    CheckLogInput(l.log, start, "the starting parameter file");
  }

  IdentifyResult out;
  out.initial = start;
  out.init = options.init;
  // --init auto: the start of the free constants from the logs (the fixed
  // ones, bounds and structure from the file); --auto-fix holds a parameter
  // at this start.
  Parameters anchor = start;
  FitOptions fit_options = EffectiveFitOptions(options);
  out.loose_continuity_ratio = fit_options.loose_continuity_ratio;
  if (options.init == InitKind::kAuto) {
    InitialEstimateOptions io = options.init_options;
    io.num_threads = options.fit.num_threads;
    if (AnySpeedScale(options.fit)) {
      out.speed_scale_search =
          SearchSpeedScale(fit_logs, start, spec, io, options.fit.fit_speed_scale);
      out.speed_scale_searched = true;
      out.init_estimate = out.speed_scale_search.estimate;
      fit_options.speed_scale_start = out.speed_scale_search.scale;
    } else {
      out.init_estimate = EstimateInitialParameters(fit_logs, start, spec, io);
    }
    anchor = out.init_estimate.start;
  }
  ParameterSpec round_spec = spec;
  Parameters round_start = anchor;
  std::vector<LogEstimate> anchor_states;  // empty: the first round guesses its states
  const std::vector<LogEstimate> none;
  if (options.init == InitKind::kAuto) {
    out.anchor_fit =
        AnchorAtPitchInertia(fit_logs, anchor, spec, &fit_options, &round_start, &anchor_states);
  }
  for (int round = 0;; ++round) {
    // Later rounds start from an estimate with constants reset to the anchor,
    // whose motion no earlier fit's states follow: guessed from the logs.
    out.fit = FitParameters(fit_logs, round_start, round_spec, fit_options,
                            round == 0 ? anchor_states : none);
    // Only from --init auto's computed start, where a far start comes from: a
    // start the user gave stays the analysis's unit (with --auto-fix on short
    // angles-only logs from Table I the repeat changed which constants the
    // rounds fixed, and the last round no longer converged).
    if (options.init == InitKind::kAuto && out.fit.ok() && FarFromStart(out.fit)) {
      out.fit = RefitAtEstimate(fit_logs, out.fit, round_spec, fit_options);
    }
    fit_options.speed_scale_start = ScaleStart(out.fit, fit_options);  // the next round's
    FitRound fr;
    fr.iterations = out.fit.solver.iterations;
    fr.final_cost = out.fit.solver.final_cost;
    fr.status = out.fit.status;
    fr.unidentifiable = out.fit.unidentifiable;
    // A fit that ran into the iteration limit while creeping along a
    // near-null direction is fixed and repeated as well.
    const bool usable = out.fit.ok() || (out.fit.status == FitStatus::kIterationLimit &&
                                         !out.fit.null_directions.empty());
    const bool more = options.auto_fix && usable && !out.fit.unidentifiable.empty() &&
                      round < options.max_auto_fix_rounds;
    if (more) {
      fr.fixed_after = ToFix(out.fit);
      // Never fix every free parameter.
      if (static_cast<int>(fr.fixed_after.size()) >= round_spec.NumFree()) fr.fixed_after.clear();
    }
    out.rounds.push_back(fr);
    if (fr.fixed_after.empty()) break;
    round_start = out.fit.estimate;
    for (int i : fr.fixed_after) {
      round_spec.free[i] = false;
      round_start[i] = anchor[i];
      out.auto_fixed.push_back(i);
    }
  }
  out.warnings = out.fit.warnings;
  if (!out.auto_fixed.empty()) {
    std::string names;
    for (int i : out.auto_fixed) names += std::string(names.empty() ? "" : ", ") + ParameterTable()[i].name;
    out.warnings.push_back("`auto_fix` held " + names +
                           (options.init == InitKind::kAuto ? " at the start computed by `init` auto"
                                                            : " at the INIT value") +
                           ": the other estimates and their standard errors are "
                           "conditional on that value (biased if it is wrong)");
  }
  if (!out.fit.ok()) {
    out.message = out.fit.message;
    return out;
  }

  const Parameters& p = out.fit.estimate;
  std::array<bool, kNx> channels = options.fit.use_channel;
  // With encoder offsets (offsets.h) the training logs are validated on their
  // offset-corrected data, y - offset; held-out logs as logged. With speed
  // scales (speed_scale.h) every log with its rotor speeds in rad/s.
  const std::array<double, kNx> speed = FittedSpeedScales(out.fit);
  const bool any_scale = AnySpeedScale(options.fit);
  std::vector<Log> corrected, held_out;
  bool any_offset = any_scale;
  for (const LogEstimate& est : out.fit.logs) {
    for (int c = 0; c < kNx; ++c) any_offset = any_offset || est.offset_fitted[c];
  }
  for (size_t l = 0; any_offset && l < train.size(); ++l) {
    corrected.push_back(ScaleSpeedColumns(train[l].log, speed));
    const LogEstimate& est = out.fit.logs[l];
    for (StateVector& x : corrected.back().x) {
      for (int c = 0; c < kNx; ++c) {
        if (est.offset_fitted[c]) x(c) -= est.offset[c];
      }
    }
  }
  auto TrainLog = [&](size_t l) -> const Log& { return any_offset ? corrected[l] : train[l].log; };
  FitOptions vfit = options.fit;  // noise levels in the validated logs' units
  for (int c = 0; c < kNx; ++c) {
    if (speed[c] > 0) vfit.noise_sigma[c] *= speed[c];
    if (speed[c] > 0) vfit.quantization[c] *= speed[c];
  }
  // Held-out logs: rotor speeds in rad/s, then their initial state (and,
  // with fit_offsets, their own encoder offsets) fitted on the first
  // x0_window_seconds with the parameters fixed; validated on y - offset.
  std::vector<InitialStateEstimate> held_out_x0;
  for (size_t l = 0; l < validate.size(); ++l) {
    held_out.push_back(any_scale ? ScaleSpeedColumns(validate[l].log, speed) : validate[l].log);
    held_out_x0.push_back(
        EstimateInitialState(held_out.back(), p, options.x0_window_seconds, vfit));
    for (StateVector& x : held_out.back().x) {
      for (int c = 0; c < kNx; ++c) {
        if (held_out_x0.back().offset_fitted[c]) x(c) -= held_out_x0.back().offset[c];
      }
    }
  }
  auto HeldOutLog = [&](size_t l) -> const Log& { return held_out[l]; };
  if (options.validate_training) {
    for (size_t l = 0; l < train.size(); ++l) {
      LogValidation v =
          ValidateOnLog(train[l].name, TrainLog(l), p, out.fit.logs[l].x0, channels, options.simulator);
      v.x0_source = "fit";
      out.validation.push_back(std::move(v));
    }
  }
  for (size_t h = 0; h < validate.size(); ++h) {
    const IdentifyLog& l = validate[h];
    const InitialStateEstimate& x0 = held_out_x0[h];
    if (!x0.ok) {
      out.warnings.push_back("held-out log " + l.name + ": " + x0.message +
                             "; using the first-row guess");
    }
    LogValidation v = ValidateOnLog(l.name, HeldOutLog(h), p, x0.x0, channels, options.simulator);
    v.held_out = true;
    char buf[160];
    bool offsets = false;
    for (int c = 0; c < kNx; ++c) offsets = offsets || x0.offset_fitted[c];
    if (offsets) {
      std::snprintf(buf, sizeof buf,
                    "encoder offsets fitted on the whole log in %d windows of %g s, x0 on the "
                    "first (parameters fixed)",
                    x0.num_windows, options.x0_window_seconds);
    } else {
      std::snprintf(buf, sizeof buf, "x0 fitted on the first %g s (parameters fixed)",
                    options.x0_window_seconds);
    }
    v.x0_source = x0.ok ? buf : "first-row guess (x0 fit failed)";
    v.offset_fitted = x0.offset_fitted;
    v.offset = x0.offset;
    v.offset_std_error = x0.offset_std_error;
    out.validation.push_back(std::move(v));
  }
  PredictionOptions po;
  po.horizon_seconds = options.prediction_horizon_seconds;
  po.substeps = options.fit.substeps;
  po.noise_sigma = vfit.noise_sigma;
  po.quantization = vfit.quantization;
  po.simulator = options.simulator;
  for (size_t l = 0; l < out.validation.size(); ++l) {
    LogValidation& v = out.validation[l];
    const Log& log = v.held_out ? HeldOutLog(l - (options.validate_training ? train.size() : 0))
                                : TrainLog(l);
    v.prediction = PredictKStep(log, p, v.x0, channels, po);
    if (v.divergence.diverged) {
      out.warnings.push_back("the free run on " + v.name + " diverged at t = " +
                             FormatTime(v.divergence.at_s) + " s (" + v.divergence.reason +
                             "): no free-run fit %; judge the model by its k-step prediction");
    }
    if (!v.prediction.ok) {
      out.warnings.push_back("the k-step prediction on " + v.name + " failed: " +
                             v.prediction.message);
    }
    for (const ChannelScore& s : v.prediction.scores) {
      if ((s.channel == kAlphaV || s.channel == kAlphaH) &&
          s.noise_limited_fit_percent < kNoiseLimitWarningPercent) {
        out.warnings.push_back(
            v.name + ": the noise alone limits the " + StateName(s.channel) + " fit % to " +
            FormatDouble(std::round(s.noise_limited_fit_percent * 10) / 10) +
            " (a perfect model's, at the fit's noise level): the angle moves too little to "
            "judge the model there; a more exciting experiment moves it more");
      }
    }
  }
  std::set<int> missed;
  for (size_t l = 0; l < train.size() && l < out.fit.logs.size(); ++l) {
    const LogEstimate& est = out.fit.logs[l];
    if (est.residuals.size() != train[l].log.size()) continue;
    LogResidualTests lt;
    lt.name = train[l].name;
    for (int c = 0; c < kNx; ++c) {
      if (!est.channels[c]) continue;
      std::vector<double> e(est.residuals.size());
      for (size_t k = 0; k < e.size(); ++k) e[k] = est.residuals[k](c);
      lt.channels.push_back(TestResiduals(c, e, train[l].log.u, options.residual));
      if (!lt.channels.back().pass) missed.insert(c);
    }
    out.residual_tests.push_back(std::move(lt));
  }
  out.missed_channels.assign(missed.begin(), missed.end());
  out.ok = true;
  return out;
}

// `init` params: the fit as asked; on logs without a rotor speed, a fit worth
// retrying is repeated with the continuation (IdentifyOptions::
// loose_continuity_auto). Measured (docs/identify.md "Angles-only logs from a
// parameter file"): on angles-only closed-loop logs the stiff fit from the
// truth stopped at a local minimum 3.2-3.5 x the noise level and from x / 2 at
// the iteration limit, where the continuation reached the noise level and
// the optimum; on the shipped open-loop angles-only logs the stiff fit
// converges (58 iterations) and the continuation's last stage creeps along
// the main rotor's undetermined speed scale to the iteration limit, hence a
// retry rather than a default.
IdentifyResult IdentifyFromFile(const std::vector<IdentifyLog>& train,
                                const std::vector<IdentifyLog>& validate, const Parameters& start,
                                const ParameterSpec& spec, const IdentifyOptions& options) {
  IdentifyResult first = IdentifyOnce(train, validate, start, spec, options);
  if (!ContinuationLeftToIdentify(options) || AnyRotorSpeedLogged(train, options.fit) ||
      !WorthRetrying(first)) {
    return first;
  }
  IdentifyOptions o = options;
  o.fit.loose_continuity_ratio = kAutoLooseContinuity;
  IdentifyResult second = IdentifyOnce(train, validate, start, spec, o);
  const bool keep = KeepRetry(first.fit, second.fit);
  IdentifyResult& kept = keep ? second : first;
  kept.continuation_retry.tried = true;
  kept.continuation_retry.kept = keep;
  kept.continuation_retry.stiff_status = first.fit.status;
  kept.continuation_retry.stiff_cost = first.fit.solver.final_cost;
  kept.continuation_retry.stiff_residual_variance = first.fit.residual_variance;
  kept.continuation_retry.stiff_iterations = first.fit.solver.iterations;
  kept.continuation_retry.retry_status = second.fit.status;
  kept.continuation_retry.retry_cost = second.fit.solver.final_cost;
  return std::move(kept);
}

}  // namespace

IdentifyResult Identify(const std::vector<IdentifyLog>& train,
                        const std::vector<IdentifyLog>& validate, const Parameters& start,
                        const ParameterSpec& spec, const IdentifyOptions& options) {
  if (options.init != InitKind::kAuto) return IdentifyFromFile(train, validate, start, spec, options);
  if (!options.init_smoothing_auto) return IdentifyOnce(train, validate, start, spec, options);
  // `init` auto with the smoothing left to it: kAutoSmoothing[0] first, the
  // wider one when that fit failed, left s^2 above kRetryResidualVariance or
  // left residuals the tests flag; KeepRetry chooses between them
  // (measured, docs/identify.md: the narrow kernel fits open-loop 2 x 20 s
  // tacho logs and the wide one does not; the wide one fits 2 x 6 s tacho
  // logs and closed-loop encoder logs, where the narrow one ends in local
  // minima -- one of them at s^2 1.004, the noise level, that only the
  // residual tests tell from the optimum).
  IdentifyOptions o = options;
  o.init_options.smoothing_sigma = kAutoSmoothing[0];
  IdentifyResult first = IdentifyOnce(train, validate, start, spec, o);
  first.init_smoothing_tried = {kAutoSmoothing[0]};
  if (!WorthRetrying(first)) return first;
  o.init_options.smoothing_sigma = kAutoSmoothing[1];
  IdentifyResult second = IdentifyOnce(train, validate, start, spec, o);
  IdentifyResult& kept = KeepRetry(first.fit, second.fit) ? second : first;
  kept.init_smoothing_tried = {kAutoSmoothing[0], kAutoSmoothing[1]};
  return std::move(kept);
}

}  // namespace trms
