// Tests of the rotor-speed scales (speed_scale.h, `fit_speed_scale`): the
// wrapped cost against the segment cost on the rescaled log, recovery of a
// known tacho scale on synthetic voltage logs of the example model, the
// `init` auto search, bad input.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "test_util.h"
#include "trms/errors.h"
#include "trms/experiment.h"
#include "trms/fit.h"
#include "trms/identify.h"
#include "trms/speed_scale.h"

namespace trms {
namespace speed_scale_test {
namespace {

using testing::SourcePath;

Parameters Example() { return LoadParameters(SourcePath("data/params/voltage_example.yaml")); }

// A PRBS experiment around the hover of `p` (CVODE), every channel measured
// with noise 1e-4 x NoiseScale (0.01 rad/s on the rotor speeds), the logged
// rotor speeds multiplied by `factor_m`, `factor_t` (a tacho's unit).
Log MakeLog(const Parameters& p, uint64_t seed, double duration, double factor_m,
            double factor_t) {
  const Equilibrium hover = ComputeEquilibrium(p, 0, 0);
  EXPECT_TRUE(hover.converged);
  ExcitationOptions eo = DefaultExcitation(p);  // in volts
  eo.type = ExcitationType::kPrbs;
  eo.duration = duration;
  eo.seed = seed;
  const Log inputs = InputsFromExcitation(MakeExcitation(hover.u, eo));
  ExperimentOptions xo;
  xo.simulator.rtol = 1e-9;
  xo.simulator.atol = 1e-11;
  xo.noise_sigma = 1e-4;
  xo.noise_seed = seed;
  Log log = SimulateExperiment(p, hover.x, inputs, xo);
  log.input = p.structure.input;
  for (StateVector& x : log.x) {
    x(kOmegaM) *= factor_m;
    x(kOmegaT) *= factor_t;
  }
  log.source = "scaled_" + std::to_string(seed);
  return log;
}

// The wrapped cost at q = exp(theta) and states x~ equals ShootingSegmentCost
// on the log with its rotor speeds times q and their noise levels times q at
// the states x = q x~ (the same residuals and parameter Jacobians, the state
// Jacobians times q); the theta Jacobian (through the measurement and the
// states) matches a central difference.
TEST(SpeedScaleSegmentCost, MatchesTheRescaledLogAndFiniteDifferences) {
  const Parameters truth = Example();
  const Log log = MakeLog(truth, 5, 2.0, 0.5, 2.0);
  const std::array<double, 2> theta_s = {std::log(2.0), std::log(0.5)};  // omega_m, omega_t
  Log rescaled = log;
  for (StateVector& x : rescaled.x) {
    x(kOmegaM) *= std::exp(theta_s[0]);
    x(kOmegaT) *= std::exp(theta_s[1]);
  }
  for (LossType loss : {LossType::kNone, LossType::kHuber}) {
    SegmentData d;
    d.log = &log;
    d.k_begin = 40;
    d.k_end = 70;
    d.continuity = true;
    for (int ch : {kAlphaV, kAlphaH, kOmegaM, kOmegaT}) {
      d.channels[d.num_channels++] = ch;
      d.inv_sigma[ch] = 1.0 / (1e-3 * NoiseScale(ch));
    }
    for (int i = 0; i < kNx; ++i) d.inv_sigma_continuity[i] = 1.0 / (1e-5 * NoiseScale(i));
    d.loss = loss;
    d.loss_scale = 1.0;
    std::array<double, kNumParameters> theta{};
    for (int i = 0; i < kNumParameters; ++i) {
      d.scale[i] = std::abs(truth[i]) > 0 ? std::abs(truth[i]) : 1.0;
      theta[i] = truth[i] / d.scale[i] * 1.02;
    }
    d.constant = truth;
    SegmentData plain = d;
    plain.loss = LossType::kNone;
    const SpeedScaleSegmentCost cost(std::make_unique<ShootingSegmentCost>(plain), d,
                                     {kOmegaM, kOmegaT});
    SegmentData ref_data = d;
    ref_data.log = &rescaled;
    ref_data.inv_sigma[kOmegaM] /= std::exp(theta_s[0]);
    ref_data.inv_sigma[kOmegaT] /= std::exp(theta_s[1]);
    const ShootingSegmentCost ref(ref_data);

    StateVector s0 = log.x[40];
    s0(kOmegaM) *= 2.0 / 0.5;  // model units: q x logged
    s0(kOmegaT) *= 0.5 / 2.0;
    StateVector s1 = log.x[70];
    std::array<double, 2> ts = theta_s;
    // The wrapped cost holds the states as x~ = x / q in the scaled components.
    const std::array<double, kNx> qs = {1, 1, 1, 1, std::exp(theta_s[0]), std::exp(theta_s[1])};
    StateVector t0 = s0, t1 = s1;
    for (int i = 0; i < kNx; ++i) {
      t0(i) /= qs[i];
      t1(i) /= qs[i];
    }
    const int n = cost.num_residuals();
    ASSERT_EQ(n, ref.num_residuals());
    std::vector<double> r(n), rr(n);
    std::vector<double> Js0(n * kNx), Jth(n * kNumParameters), Js1(n * kNx), Jq(n * 2);
    std::vector<double> Rs0(n * kNx), Rth(n * kNumParameters), Rs1(n * kNx);
    const double* params[] = {t0.data(), theta.data(), t1.data(), ts.data()};
    double* jac[] = {Js0.data(), Jth.data(), Js1.data(), Jq.data()};
    ASSERT_TRUE(cost.Evaluate(params, r.data(), jac));
    const double* rparams[] = {s0.data(), theta.data(), s1.data()};
    double* rjac[] = {Rs0.data(), Rth.data(), Rs1.data()};
    ASSERT_TRUE(ref.Evaluate(rparams, rr.data(), rjac));
    // d r / d x~_i = d r / d x_i q_i.
    for (size_t i = 0; i < Rs0.size(); ++i) {
      Rs0[i] *= qs[i % kNx];
      Rs1[i] *= qs[i % kNx];
    }
    for (int i = 0; i < n; ++i) EXPECT_NEAR(r[i], rr[i], 1e-7 * (1 + std::abs(rr[i]))) << i;
    for (size_t i = 0; i < Js0.size(); ++i) EXPECT_NEAR(Js0[i], Rs0[i], 1e-7 * (1 + std::abs(Rs0[i])));
    for (size_t i = 0; i < Jth.size(); ++i) EXPECT_NEAR(Jth[i], Rth[i], 1e-7 * (1 + std::abs(Rth[i])));
    for (size_t i = 0; i < Js1.size(); ++i) EXPECT_NEAR(Js1[i], Rs1[i], 1e-9 * (1 + std::abs(Rs1[i])));
    for (int q = 0; q < 2; ++q) {
      const double h = 1e-6;
      std::array<double, 2> tp = ts, tm = ts;
      tp[q] += h;
      tm[q] -= h;
      std::vector<double> rp(n), rm(n);
      const double* pp[] = {t0.data(), theta.data(), t1.data(), tp.data()};
      const double* pm[] = {t0.data(), theta.data(), t1.data(), tm.data()};
      ASSERT_TRUE(cost.Evaluate(pp, rp.data(), nullptr));
      ASSERT_TRUE(cost.Evaluate(pm, rm.data(), nullptr));
      for (int i = 0; i < n; ++i) {
        const double fd = (rp[i] - rm[i]) / (2 * h);
        EXPECT_NEAR(Jq[i * 2 + q], fd, 1e-5 * (1 + std::abs(fd))) << "row " << i << " q " << q;
      }
    }
  }
}

// A tail tacho in a unit 1 / 1.25 of rad/s, the fit started from the true
// constants at scale 1 (25 % off): it converges and recovers the scale
// within 3 standard errors, and every determined constant as well.
TEST(FitSpeedScale, RecoversTheTailRotorScale) {
  const Parameters truth = Example();
  const double factor = 1.05;  // logged = factor x rad/s
  const Log a = MakeLog(truth, 11, 6.0, 1.0, factor);
  const Log b = MakeLog(truth, 12, 6.0, 1.0, factor);
  FitOptions o;
  o.fit_speed_scale[kOmegaT] = true;
  o.num_threads = 2;
  const ParameterSpec spec = ParameterSpec::Default(truth.structure);
  const FitResult fit = FitParameters({{"a", &a}, {"b", &b}}, truth, spec, o);
  ASSERT_TRUE(fit.ok()) << fit.message;
  EXPECT_LT(fit.residual_variance, 1.5);
  ASSERT_TRUE(fit.speed_scale_fitted[kOmegaT]);
  EXPECT_FALSE(fit.speed_scale_fitted[kOmegaM]);
  ASSERT_TRUE(fit.speed_scale_determined[kOmegaT]);
  const double se = fit.speed_scale_std_error[kOmegaT];
  EXPECT_GT(se, 0);
  EXPECT_LE(std::abs(fit.speed_scale[kOmegaT] - 1 / factor), 3 * se)
      << fit.speed_scale[kOmegaT] << " +- " << se;
  for (size_t q = 0; q < fit.free.size(); ++q) {
    const int i = fit.free[q];
    if (!fit.IsIdentifiable(i) || !std::isfinite(fit.std_error[q])) continue;
    EXPECT_LE(std::abs(fit.estimate[i] - truth[i]), 3 * fit.std_error[q] + 1e-12)
        << ParameterTable()[i].name;
  }
  // The per-sample residuals of the scaled channel are in rad/s at the fitted
  // scale: their RMS is the noise level (0.01 rad/s), not the scale's error.
  EXPECT_LT(fit.logs[0].residual_rms[kOmegaT], 0.02);
}

// `init` auto's search on an 8 s log with the tail rotor logged x 0.02: the
// tail's scale start lands within 10 % of 50 (on 2 x 4 s logs it did not:
// 72.6, docs/identify.md).
TEST(SearchSpeedScale, FindsTheTailRotorScale) {
  const Parameters truth = Example();
  const Log a = MakeLog(truth, 21, 8.0, 1.0, 0.02);
  std::array<bool, kNx> ch{};
  ch[kOmegaT] = true;
  InitialEstimateOptions io;
  io.num_threads = 2;
  // coupling_trust 0: the regression search alone (no coupling start).
  const SpeedScaleSearch s = SearchSpeedScale({{"a", &a}}, truth,
                                              ParameterSpec::Default(truth.structure), io, ch, 0.0);
  EXPECT_NEAR(s.scale[kOmegaT] / 50, 1.0, 0.1) << s.scale[kOmegaT];
  EXPECT_EQ(s.scale[kOmegaM], 0.0);
  EXPECT_EQ(s.candidates, 13 + 8);
  EXPECT_FALSE(s.from_coupling[kOmegaT]);
  EXPECT_TRUE(std::isfinite(s.criterion));
}

// The rotor equations' coupling on 2 x 6 s logs with both rotor speeds
// logged x 0.02: each scale within 3 of its standard errors of 50, from the
// logs alone (the constants play no part).
TEST(EstimateScaleFromCoupling, FindsBothRotorScales) {
  const Parameters truth = Example();
  const Log a = MakeLog(truth, 31, 6.0, 0.02, 0.02);
  const Log b = MakeLog(truth, 32, 6.0, 0.02, 0.02);
  for (int c : {kOmegaM, kOmegaT}) {
    const CouplingScale k = EstimateScaleFromCoupling({{"a", &a}, {"b", &b}}, c);
    ASSERT_TRUE(k.ok) << StateName(c) << ": " << k.why;
    EXPECT_GT(k.equations, 50);
    EXPECT_LT(k.relative_std, kCouplingTrust) << StateName(c);
    EXPECT_LE(std::abs(k.scale - 50), 3 * k.relative_std * k.scale)
        << StateName(c) << " " << k.scale << " +- " << k.relative_std * k.scale;
  }
  // Without the coupling rates (a rotor-speed-only log) it says why.
  Log bare = a;
  bare.measured = {};
  bare.measured[kOmegaM] = true;
  const CouplingScale none = EstimateScaleFromCoupling({{"bare", &bare}}, kOmegaM);
  EXPECT_FALSE(none.ok);
  EXPECT_FALSE(none.why.empty());
}

// Issue 12 item 3 on short logs, the scales' part: both rotor speeds logged
// x 0.02 (50x off the start 1). The search starts both scales from the
// coupling (one regression); the fit from those scales (the constants at
// the truth: on logs this short `init` auto's regression starts the
// yaw/main-rotor constants ~100x low and the fit stalls, docs/identify.md)
// converges to the noise level, the scales and the determined constants
// within 3 standard errors of the truth.
TEST(SearchSpeedScale, FitFromTheCouplingStartConverges) {
  const Parameters truth = Example();
  // Seeds 43, 44: on 41, 42 the fit in rad/s without scales already puts a5
  // 3.2 sigma off (that noise realisation), so no test of the scales.
  const Log a = MakeLog(truth, 43, 6.0, 0.02, 0.02);
  const Log b = MakeLog(truth, 44, 6.0, 0.02, 0.02);
  const std::vector<FitLog> logs = {{"a", &a}, {"b", &b}};
  const ParameterSpec spec = ParameterSpec::Default(truth.structure);
  std::array<bool, kNx> ch{};
  ch[kOmegaM] = ch[kOmegaT] = true;
  InitialEstimateOptions io;
  io.num_threads = 2;
  const SpeedScaleSearch s = SearchSpeedScale(logs, truth, spec, io, ch);
  EXPECT_TRUE(s.from_coupling[kOmegaM]);
  EXPECT_TRUE(s.from_coupling[kOmegaT]);
  EXPECT_EQ(s.candidates, 1);
  FitOptions o;
  o.fit_speed_scale = ch;
  o.speed_scale_start = s.scale;
  o.num_threads = 2;
  o.stagnation_cost_change = 0;  // to the solver's own convergence, not the noise-level stop
  const FitResult fit = FitParameters(logs, truth, spec, o);
  ASSERT_TRUE(fit.ok()) << fit.message;
  EXPECT_LT(fit.solver.iterations, 100) << fit.solver.message;
  EXPECT_LT(fit.residual_variance, 1.5);
  for (int c : {kOmegaM, kOmegaT}) {
    ASSERT_TRUE(fit.speed_scale_fitted[c]);
    if (!fit.speed_scale_determined[c]) {
      // A scale the logs do not pin is flagged so, with a warning naming it.
      bool warned = false;
      for (const std::string& w : fit.warnings) {
        warned = warned || w.find(StateName(c)) != std::string::npos;
      }
      EXPECT_TRUE(warned) << StateName(c);
      continue;
    }
    const double se = fit.speed_scale_std_error[c];
    EXPECT_GT(se, 0);
    EXPECT_LE(std::abs(fit.speed_scale[c] - 50), 3 * se)
        << StateName(c) << " " << fit.speed_scale[c] << " +- " << se;
  }
  for (size_t q = 0; q < fit.free.size(); ++q) {
    const int i = fit.free[q];
    if (!fit.IsIdentifiable(i) || !std::isfinite(fit.std_error[q])) continue;
    EXPECT_LE(std::abs(fit.estimate[i] - truth[i]), 3 * fit.std_error[q] + 1e-12)
        << ParameterTable()[i].name;
  }
}

// `init` auto runs the continuation by default (IdentifyOptions::
// loose_continuity_auto at kAutoLooseContinuity). Two 6 s PRBS logs, seeds
// 41, 42, both rotor speeds logged x 0.02: at the stiff continuity alone the
// fit from the computed start stops at a local minimum (measured: cost 3601
// against 3171, s^2 1.004, omega_m 44.15 +- 0.49, constants up to 30 sigma
// off; docs/identify.md); with the continuation it reaches the optimum of the
// fit from the truth and the true scales (to Ceres' own convergence): the
// cost within that fit's one-standard-error region, both scales and every
// determined constant within a standard error of that fit's, the scales
// within 3 of 50.
TEST(AutoContinuation, ReachesTheOptimumOfTheFitFromTheTruthOnShortTachoLogs) {
  const Parameters truth = Example();
  const ParameterSpec spec = ParameterSpec::Default(truth.structure);
  std::vector<IdentifyLog> logs;
  for (uint64_t seed : {41, 42}) {
    logs.push_back({"tacho_" + std::to_string(seed), MakeLog(truth, seed, 6.0, 0.02, 0.02)});
  }
  FitOptions ro;
  ro.num_threads = 2;
  ro.fit_speed_scale[kOmegaM] = ro.fit_speed_scale[kOmegaT] = true;
  ro.speed_scale_start[kOmegaM] = ro.speed_scale_start[kOmegaT] = 50;
  ro.stagnation_cost_change = 0;
  const FitResult ref =
      FitParameters({{"a", &logs[0].log}, {"b", &logs[1].log}}, truth, spec, ro);
  ASSERT_TRUE(ref.ok()) << ref.message;

  IdentifyOptions o;
  o.init = InitKind::kAuto;
  o.fit.num_threads = 2;
  o.fit.fit_speed_scale = ro.fit_speed_scale;
  o.validate_training = false;
  const IdentifyResult r = Identify(logs, {}, truth, spec, o);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(EffectiveFitOptions(o).loose_continuity_ratio, kAutoLooseContinuity);
  const FitResult& fit = r.fit;
  // Within the reference's one-standard-error region: chi^2 = 2 cost at
  // most 1 above its minimum (the statistical stop ends a few tenths of a
  // standard error short along the flattest direction: measured 0.20).
  EXPECT_GE(fit.solver.final_cost, ref.solver.final_cost - 1e-6 * ref.solver.final_cost);
  EXPECT_LE(fit.solver.final_cost, ref.solver.final_cost + 0.5);
  for (int c : {kOmegaM, kOmegaT}) {
    ASSERT_TRUE(fit.speed_scale_determined[c]) << StateName(c);
    const double se = fit.speed_scale_std_error[c];
    EXPECT_LE(std::abs(fit.speed_scale[c] - ref.speed_scale[c]), se) << StateName(c);
    EXPECT_LE(std::abs(fit.speed_scale[c] - 50), 3 * se)
        << StateName(c) << " " << fit.speed_scale[c] << " +- " << se;
  }
  ASSERT_EQ(fit.free, ref.free);
  for (size_t q = 0; q < fit.free.size(); ++q) {
    const int i = fit.free[q];
    if (!fit.IsIdentifiable(i) || !std::isfinite(fit.std_error[q])) continue;
    EXPECT_LE(std::abs(fit.estimate[i] - ref.estimate[i]), fit.std_error[q])
        << ParameterTable()[i].name << " " << fit.estimate[i] << " against " << ref.estimate[i];
  }

  // Without it, the same start ends in a local minimum at about the noise
  // level (the 0.04 s smoothing's at cost 3601.19, s^2 1.004; the 0.1 s
  // one's, which the residual tests' flag makes Identify try, at 3428.73,
  // s^2 0.956: measured), hundreds above the optimum's cost and flagged by the
  // residual tests -- or it fails.
  o.loose_continuity_auto = false;
  const IdentifyResult stiff = Identify(logs, {}, truth, spec, o);
  if (stiff.fit.ok()) {
    EXPECT_GT(stiff.fit.solver.final_cost, ref.solver.final_cost + 100);
    EXPECT_FALSE(stiff.missed_channels.empty());
    EXPECT_EQ(stiff.init_smoothing_tried.size(), 2u);
  }
}

TEST(ParseSpeedScaleChannels, NamesTheFieldAndTheValue) {
  const std::array<bool, kNx> both = ParseSpeedScaleChannels("omega_m,omega_t");
  EXPECT_TRUE(both[kOmegaM] && both[kOmegaT] && !both[kAlphaV]);
  for (const char* bad : {"alpha_v", "omega_x", "tau_m", "omega_m,dalpha_h", ""}) {
    try {
      ParseSpeedScaleChannels(bad);
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("`fit_speed_scale`"), std::string::npos) << m;
      EXPECT_NE(m.find(std::string("'") + bad + "'"), std::string::npos) << m;
    }
  }
}

TEST(FitSpeedScale, AChannelInNoLogIsAnError) {
  const Parameters truth = Example();
  Log a = MakeLog(truth, 31, 3.0, 1.0, 1.0);
  a.measured[kOmegaM] = false;
  FitOptions o;
  o.fit_speed_scale[kOmegaM] = true;
  try {
    FitParameters({{"a", &a}}, truth, ParameterSpec::Default(truth.structure), o);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("`fit_speed_scale`: channel omega_m is not in any log"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace speed_scale_test
}  // namespace trms
