#include "trms/closed_loop_excitation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "trms/care.h"
#include "trms/errors.h"
#include "trms/io.h"

namespace trms {

HoverLqrDesign DesignHoverLqr(const Parameters& p, const ControllerConfig& config, double alpha_v,
                              double alpha_h) {
  std::string why;
  if (!config.IsValid(&why)) throw InputError("controller: " + why);
  if (!std::isfinite(alpha_v) || !std::isfinite(alpha_h)) {
    throw InputError("`hover` " + FormatDouble(alpha_v) + "," + FormatDouble(alpha_h) +
                     ": the angles must be finite [rad]");
  }
  const Equilibrium eq = ComputeEquilibrium(p, alpha_v, alpha_h);
  if (!eq.converged) {
    throw InputError("`hover` " + FormatDouble(alpha_v) + "," + FormatDouble(alpha_h) +
                     ": the model has no equilibrium there (residual " +
                     FormatDouble(eq.residual) + ")");
  }
  const Linearization lin = Linearize(p, eq.x, eq.u);
  if (!lin.ok) {
    throw InputError("`hover` " + FormatDouble(alpha_v) + "," + FormatDouble(alpha_h) +
                     ": the model is not defined at its equilibrium");
  }
  FixedCareSolver<kNx, kNu> care;
  const auto& res = care.Solve(lin.A, lin.B, config.Q, config.R);
  if (res.status != CareStatus::kSuccess) {
    throw InputError("`hover` " + FormatDouble(alpha_v) + "," + FormatDouble(alpha_h) +
                     ": no LQR with the controller's Q and R there: CARE " +
                     CareStatusName(res.status) +
                     (res.message[0] == '\0' ? std::string() : " (" + std::string(res.message) + ")"));
  }
  for (int j = 0; j < kNu; ++j) {
    if (!(eq.u(j) > config.u_min(j) && eq.u(j) < config.u_max(j))) {
      throw InputError("`hover` " + FormatDouble(alpha_v) + "," + FormatDouble(alpha_h) +
                       ": its input " + FormatDouble(eq.u(j)) + " is outside the controller's box [" +
                       FormatDouble(config.u_min(j)) + ", " + FormatDouble(config.u_max(j)) +
                       "] (u_min/u_max)");
    }
  }
  HoverLqrDesign d;
  d.x_hover = eq.x;
  d.u_hover = eq.u;
  d.K = res.K;
  return d;
}

InputSequence DitherOf(const InputSequence& excitation, const InputVector& u_hover) {
  InputSequence d = excitation;
  for (auto& u : d.u) u -= u_hover;
  return d;
}

namespace {

void CheckInputs(const ControllerConfig& config, const InputSequence& dither,
                 const ClosedLoopExcitationOptions& o) {
  if (!(o.noise_sigma >= 0 && o.noise_sigma <= 1e3)) {
    throw InputError("`noise_sigma` " + FormatDouble(o.noise_sigma) + ": must be in [0, 1000]");
  }
  if (!(o.divergence_angle > 0 && std::isfinite(o.divergence_angle))) {
    throw InputError("`divergence_angle` " + FormatDouble(o.divergence_angle) +
                     ": must be finite and > 0 [rad]");
  }
  std::string why;
  if (!o.simulator.IsValid(&why)) throw InputError("simulator: " + why);
  if (dither.t.size() < 2 || dither.u.size() != dither.t.size()) {
    throw InputError("dither: " + std::to_string(dither.t.size()) + " times and " +
                     std::to_string(dither.u.size()) + " inputs (at least 2 samples, one input each)");
  }
  for (size_t k = 0; k < dither.t.size(); ++k) {
    if (!std::isfinite(dither.t[k]) || !dither.u[k].allFinite()) {
      throw InputError("dither: sample " + std::to_string(k) + " is not finite");
    }
    if (k == 0) continue;
    const double dt = dither.t[k] - dither.t[k - 1];
    // The controller acts every sample: the dither runs at its sample time.
    if (!(std::abs(dt - config.delta) <= 1e-9 * std::max(1.0, config.delta))) {
      throw InputError("`dt` " + FormatDouble(dt) + " (at sample " + std::to_string(k) +
                       "): the controller's delta is " + FormatDouble(config.delta) +
                       " s; the excitation must run at it");
    }
  }
}

}  // namespace

ClosedLoopExcitationResult SimulateClosedLoopExcitation(const Parameters& p,
                                                        const ControllerConfig& config,
                                                        const InputSequence& dither,
                                                        const ClosedLoopExcitationOptions& o) {
  CheckInputs(config, dither, o);
  ClosedLoopExcitationResult r;
  r.design = DesignHoverLqr(p, config, o.alpha_v, o.alpha_h);
  const HoverLqrDesign& lqr = r.design;
  const double reference[2] = {o.alpha_v, o.alpha_h};

  Simulator sim(p, o.simulator);
  sim.Reset(dither.t.front(), lqr.x_hover);
  // The same noise stream as SimulateExperiment (trms simulate --noise).
  std::mt19937_64 rng(o.noise_seed ^ 0x9E3779B97F4A7C15ULL);
  std::normal_distribution<double> normal(0.0, 1.0);

  for (Log* log : {&r.inputs, &r.log}) {
    log->input = p.structure.input;
    log->t.reserve(dither.t.size());
    log->u.reserve(dither.t.size());
    log->x.reserve(dither.t.size());
  }
  r.inputs.source = "closed-loop inputs";
  r.log.source = "closed-loop log";
  r.log.measured = o.columns;
  const size_t n = dither.t.size();
  for (size_t k = 0; k < n; ++k) {
    const StateVector& x = sim.state();
    for (int i = 0; i < 2; ++i) {
      const double dev = std::abs(x(i) - reference[i]);
      r.max_deviation = std::max(r.max_deviation, dev);
      if (!r.diverged && dev > o.divergence_angle) {
        r.diverged = true;
        r.diverged_at = dither.t[k];
        char what[96];
        std::snprintf(what, sizeof what, "%s %.3g rad from the reference", i == 0 ? "pitch" : "yaw",
                      dev);
        r.divergence = what;
      }
    }
    StateVector y = x;
    if (o.noise_sigma > 0) {
      for (int i = 0; i < kNx; ++i) y(i) += o.noise_sigma * NoiseScale(i) * normal(rng);
    }
    InputVector u = lqr.u_hover - lqr.K * (y - lqr.x_hover) + dither.u[k];
    bool clamped = false;
    for (int j = 0; j < kNu; ++j) {
      // On a bound: clamped onto it, or the sum landing on it exactly.
      u(j) = std::clamp(u(j), config.u_min(j), config.u_max(j));
      if (u(j) == config.u_min(j) || u(j) == config.u_max(j)) {
        ++r.on_bound[j];
        clamped = true;
      }
    }
    if (clamped) ++r.samples_on_bound;
    r.inputs.t.push_back(dither.t[k]);
    r.inputs.u.push_back(u);
    r.inputs.x.push_back(StateVector::Zero());
    r.log.t.push_back(dither.t[k]);
    r.log.u.push_back(u);
    for (int i = 0; i < kNx; ++i) {
      if (!o.columns[i]) y(i) = 0;
    }
    r.log.x.push_back(y);
    if (k + 1 == n) break;
    const AdvanceOutcome out = sim.Advance(dither.t[k + 1], u, DisturbanceFn());
    if (!out.ok()) {
      if (!r.diverged) {
        r.diverged = true;
        r.diverged_at = out.t;
        r.divergence = std::string("plant ") + SimStatusName(out.status) + ": " + out.message;
      }
      break;
    }
  }
  r.samples = r.inputs.size();
  r.saturation_share = static_cast<double>(r.samples_on_bound) / static_cast<double>(r.samples);
  return r;
}

}  // namespace trms
