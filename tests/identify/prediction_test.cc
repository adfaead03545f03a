// Tests of the k-step prediction, the free-run divergence test (validation.h)
// and the residual tests (residual_analysis.h), on data from an
// open-loop-unstable beam logged in closed loop and from a TRMS of a
// different structure than trms's model.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "../spectra.h"
#include "closed_loop_log.h"
#include "test_util.h"
#include "trms/care.h"
#include "trms/errors.h"
#include "trms/excitation.h"
#include "trms/experiment.h"
#include "trms/identify.h"
#include "trms/residual_analysis.h"
#include "trms/validation.h"

namespace trms {
namespace prediction_test {
namespace {

using testing::SourcePath;
using testing::ClosedLoopLog;
using testing::kHoverPitch;
using testing::UnstableRig;

Parameters Truth() { return LoadParameters(SourcePath("data/params/true_example.yaml")); }

// ---------------------------------------------------------------------------
// Residual tests on synthetic series

TEST(ResidualTests, NormalQuantile) {
  EXPECT_NEAR(NormalQuantile(0.995), 2.5758293035489, 1e-9);
  EXPECT_NEAR(NormalQuantile(0.5), 0.0, 1e-12);
  EXPECT_NEAR(NormalQuantile(0.025), -1.959963984540054, 1e-9);
}

TEST(ResidualTests, WhiteNoisePassesColouredAndInputDrivenFail) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal(0, 1);
  const size_t n = 5000;
  std::vector<InputVector> u(n);
  std::vector<double> white(n), ar(n), driven(n);
  double a = 0;
  for (size_t k = 0; k < n; ++k) {
    u[k] = InputVector(normal(rng), (k / 50) % 2 ? 1.0 : -1.0);  // white tau_m, square tau_t
    white[k] = normal(rng);
    a = 0.5 * a + normal(rng);
    ar[k] = a;
  }
  for (size_t k = 0; k < n; ++k) driven[k] = white[k] + (k >= 3 ? 0.3 * u[k - 3](0) : 0.0);
  const ChannelResidualTest w = TestResiduals(0, white, u);
  EXPECT_TRUE(w.pass) << w.autocorrelation.max_abs << " " << w.cross[0].max_abs;
  EXPECT_NEAR(w.band, 2.5758 / std::sqrt(5000.0), 1e-4);
  EXPECT_GT(w.band_simultaneous, w.band);
  EXPECT_EQ(w.autocorrelation.lags.size(), 26u);
  EXPECT_DOUBLE_EQ(w.autocorrelation.values[0], 1.0);
  EXPECT_EQ(w.cross[0].lags.size(), 51u);
  const ChannelResidualTest c = TestResiduals(0, ar, u);
  EXPECT_FALSE(c.pass);
  EXPECT_FALSE(c.autocorrelation.pass);
  EXPECT_EQ(c.autocorrelation.max_lag, 1);
  EXPECT_NEAR(c.autocorrelation.max_abs, 0.5, 0.05);
  const ChannelResidualTest d = TestResiduals(0, driven, u);
  EXPECT_FALSE(d.pass);
  EXPECT_TRUE(d.autocorrelation.pass);
  EXPECT_FALSE(d.cross[0].pass);
  EXPECT_EQ(d.cross[0].max_lag, 3);  // the residual follows tau_m 3 samples late
  EXPECT_TRUE(d.cross[1].pass);
  // A closed loop whose controller acts on the sample it logs: the input
  // follows this sample's noise (lag 0) and earlier ones' (lags < 0), as it
  // would for the true model. Reported, not tested.
  std::vector<InputVector> fed(n);
  for (size_t k = 0; k < n; ++k) {
    fed[k] = InputVector(normal(rng) - 0.5 * white[k] - (k >= 1 ? 0.3 * white[k - 1] : 0.0),
                         u[k](1));
  }
  const ChannelResidualTest cl = TestResiduals(0, white, fed);
  EXPECT_TRUE(cl.pass) << cl.cross[0].max_abs << " at lag " << cl.cross[0].max_lag;
  const auto At = [](const Correlation& c, int lag) {
    return c.values[static_cast<size_t>(lag - c.lags.front())];
  };
  EXPECT_LT(At(cl.cross[0], 0), -cl.band_simultaneous);   // ~ -0.45
  EXPECT_LT(At(cl.cross[0], -1), -cl.band_simultaneous);  // ~ -0.27
  EXPECT_GE(cl.cross[0].max_lag, 1);
  // A constant input: no cross-correlation defined, not a failure.
  std::vector<InputVector> flat(n, InputVector(1.0, 2.0));
  const ChannelResidualTest f = TestResiduals(0, white, flat);
  EXPECT_FALSE(f.cross[0].defined);
  EXPECT_TRUE(f.pass);
}

// ---------------------------------------------------------------------------
// Divergence of a free run

TEST(Divergence, AnAngleBeyondTwiceItsRangeOrAFailedRunDiverges) {
  Log log;
  log.measured = ParseStateColumns("alpha_v,alpha_h");
  SimulationResult sim;
  for (int k = 0; k < 100; ++k) {
    const double t = 0.01 * k;
    log.t.push_back(t);
    log.u.push_back(InputVector::Zero());
    StateVector x = StateVector::Zero();
    x(kAlphaV) = 0.05 * std::sin(6 * t);  // range ~0.1 rad
    log.x.push_back(x);
    StateVector xs = x;
    xs(kAlphaV) += 0.01 * std::exp(5 * t);  // grows past 0.2 rad at t ~ 0.6 s
    sim.t.push_back(t);
    sim.x.push_back(xs);
  }
  const std::array<bool, kNx> ch = log.measured;
  const Divergence d = DetectDivergence(log, sim, ch);
  ASSERT_TRUE(d.diverged);
  double range = 0;
  {
    double lo = 1, hi = -1;
    for (const auto& x : log.x) lo = std::min(lo, x(kAlphaV)), hi = std::max(hi, x(kAlphaV));
    range = hi - lo;
  }
  const double t_expected = std::log(2 * range / 0.01) / 5;
  EXPECT_NEAR(d.at_s, t_expected, 0.011);
  EXPECT_NE(d.reason.find("alpha_v"), std::string::npos);
  // The same run cut short by a failure, before the threshold: diverged at the failure.
  SimulationResult cut = sim;
  cut.x.resize(30);
  cut.outcome.status = SimStatus::kDiverged;
  cut.outcome.t = 0.3;
  cut.outcome.message = "the state left the model's domain";
  const Divergence dc = DetectDivergence(log, cut, ch);
  ASSERT_TRUE(dc.diverged);
  EXPECT_DOUBLE_EQ(dc.at_s, 0.3);
  // A close run does not diverge.
  SimulationResult good = sim;
  for (size_t k = 0; k < good.x.size(); ++k) good.x[k] = log.x[k];
  EXPECT_FALSE(DetectDivergence(log, good, ch).diverged);
}

// ---------------------------------------------------------------------------
// An open-loop-unstable beam in closed loop

std::map<int, double> ByChannel(const std::vector<ChannelScore>& scores) {
  std::map<int, double> m;
  for (const ChannelScore& s : scores) m[s.channel] = s.fit_percent;
  return m;
}

TEST(ClosedLoop, TheRigIsOpenLoopUnstableAtItsHover) {
  const Parameters p = UnstableRig();
  const Equilibrium eq = ComputeEquilibrium(p, kHoverPitch, 0);
  ASSERT_TRUE(eq.converged);
  const Linearization lin = Linearize(p, eq.x, eq.u);
  ASSERT_TRUE(lin.ok);
  const Eigen::VectorXcd ev = testing::Eigenvalues(lin.A);
  double max_re = -1e9;
  for (int i = 0; i < ev.size(); ++i) max_re = std::max(max_re, ev(i).real());
  EXPECT_GT(max_re, 0.15) << max_re;  // e-folding in < 6.7 s
  RecordProperty("max_real_eigenvalue", std::to_string(max_re));
}

// Full-state logs: the free runs of the fitted model diverge (the beam is
// unstable), the 1 s prediction on a held-out log fits >= 95 %.
TEST(ClosedLoop, FreeRunDivergesAndThePredictionFitsFullState) {
  const Parameters truth = UnstableRig();
  const std::string all = "alpha_v,alpha_h,dalpha_v,dalpha_h,omega_m,omega_t";
  const double seconds = 30.0, train_seconds = trms::testing::LogSeconds(30.0, 20.0);
  std::vector<IdentifyLog> train = {
      {"cl_prbs", ClosedLoopLog(truth, ExcitationType::kPrbs, 1, train_seconds, 0.001, all)},
      {"cl_ms", ClosedLoopLog(truth, ExcitationType::kMultisine, 2, train_seconds, 0.001, all)}};
  std::vector<IdentifyLog> held = {
      {"cl_chirp", ClosedLoopLog(truth, ExcitationType::kChirp, 3, seconds, 0.001, all)}};
  // Started 10 % off on every free parameter; what the closed loop leaves
  // unexcited is held by --auto-fix.
  Parameters start = truth;
  for (int i : ParameterSpec::Default().FreeIndices()) start[i] *= 1.1;
  IdentifyOptions o;
  o.fit.num_threads = 2;
  o.auto_fix = true;
  const IdentifyResult r = Identify(train, held, start, ParameterSpec::Default(), o);
  ASSERT_TRUE(r.ok) << r.message;
  ASSERT_EQ(r.validation.size(), 3u);
  const LogValidation& v = r.validation[2];
  ASSERT_TRUE(v.held_out);
  {
    const Log& lg = held[0].log;
    double lo = 1e9, hi = -1e9, maxerr = 0;
    for (size_t k = 0; k < lg.size(); ++k) {
      lo = std::min(lo, lg.x[k](0));
      hi = std::max(hi, lg.x[k](0));
      if (k < v.simulation.x.size()) maxerr = std::max(maxerr, std::abs(v.simulation.x[k](0) - lg.x[k](0)));
    }
    // The closed loop held the beam near its hover.
    EXPECT_LT(hi - lo, 0.3);
    EXPECT_GT(maxerr, 0.0);
  }
  EXPECT_TRUE(v.divergence.diverged);
  EXPECT_TRUE(v.scores.empty());  // no free-run fit % for a diverged run
  ASSERT_TRUE(v.prediction.ok) << v.prediction.message;
  const auto fit = ByChannel(v.prediction.scores);
  EXPECT_GE(fit.at(kAlphaV), 95.0);
  EXPECT_GE(fit.at(kAlphaH), 95.0);
  EXPECT_EQ(v.prediction.window_starts.size(), static_cast<size_t>(seconds));
  std::printf("full state: free run diverged at t = %.2f s; 1 s prediction alpha_v %.2f %%, "
              "alpha_h %.2f %%\n", v.divergence.at_s, fit.at(kAlphaV), fit.at(kAlphaH));
  // Every score has the fit % a perfect model would reach at the noise
  // levels; the fitted model comes within 1 point of it on the angles
  // (measured: 0.16 and 0.10 below it).
  for (const ChannelScore& s : v.prediction.scores) {
    ASSERT_TRUE(std::isfinite(s.noise_limited_fit_percent)) << StateName(s.channel);
    EXPECT_LT(s.noise_limited_fit_percent, 100.0);
    std::printf("  %s: %.2f %% (a perfect model: %.2f %%)\n", StateName(s.channel),
                s.fit_percent, s.noise_limited_fit_percent);
    if (s.channel == kAlphaV || s.channel == kAlphaH) {
      EXPECT_GT(s.fit_percent, s.noise_limited_fit_percent - 1.0) << StateName(s.channel);
    }
  }
}

// Angles-only logs of the same rig: the rates and rotor speeds of every
// window's start are estimated from the past angles alone.
TEST(ClosedLoop, ThePredictionFitsAnglesOnly) {
  const Parameters truth = UnstableRig();
  const double seconds = 30.0, train_seconds = trms::testing::LogSeconds(30.0, 20.0);
  const std::string angles = "alpha_v,alpha_h";
  std::vector<IdentifyLog> train = {
      {"cl_prbs", ClosedLoopLog(truth, ExcitationType::kPrbs, 1, train_seconds, 0.001, angles)},
      {"cl_ms", ClosedLoopLog(truth, ExcitationType::kMultisine, 2, train_seconds, 0.001, angles)}};
  std::vector<IdentifyLog> held = {
      {"cl_chirp", ClosedLoopLog(truth, ExcitationType::kChirp, 3, seconds, 0.001, angles)}};
  Parameters start = truth;
  for (int i : ParameterSpec::Default().FreeIndices()) start[i] *= 1.1;
  IdentifyOptions o;
  o.fit.num_threads = 2;
  o.auto_fix = true;
  const IdentifyResult r = Identify(train, held, start, ParameterSpec::Default(), o);
  ASSERT_TRUE(r.ok) << r.message;
  const LogValidation& v = r.validation.back();
  ASSERT_TRUE(v.held_out);
  EXPECT_TRUE(v.divergence.diverged);
  ASSERT_TRUE(v.prediction.ok) << v.prediction.message;
  const auto fit = ByChannel(v.prediction.scores);
  EXPECT_EQ(fit.size(), 2u);
  EXPECT_GE(fit.at(kAlphaV), 95.0);
  EXPECT_GE(fit.at(kAlphaH), 95.0);
  std::printf("angles only: free run diverged at t = %.2f s; 1 s prediction alpha_v %.2f %%, "
              "alpha_h %.2f %%\n", v.divergence.at_s, fit.at(kAlphaV), fit.at(kAlphaH));
}

// ---------------------------------------------------------------------------
// A TRMS of a different structure: the cable is not a linear spring but
// stiffens, torque -Cc (a_h - ah0) - kc3 (a_h - ah0)^3 on the yaw (an extra
// cable term trms's model does not have). Simulated here by RK4 with 10
// substeps per 10 ms sample on the ZOH inputs; the extra torque enters the
// yaw equation as trms's disturbance torque d_h does.
Log OtherPlantLog(const Parameters& p, double kc3, ExcitationType type, uint64_t seed,
                  double duration, double noise) {
  const Equilibrium hover = ComputeEquilibrium(p, 0, 0);
  EXPECT_TRUE(hover.converged);
  ExcitationOptions eo;
  eo.type = type;
  eo.duration = duration;
  eo.seed = seed;
  const InputSequence seq = MakeExcitation(hover.u, eo);
  const TrmsModel model;
  auto f = [&](const StateVector& x, const InputVector& u, StateVector* xdot) {
    const double dh = x(kAlphaH) - p.ah0;
    const double d[kNd] = {0.0, -kc3 * dh * dh * dh};
    return model(x.data(), u.data(), d, p, xdot->data());
  };
  // Start at the hover of the other plant: trms's hover with the extra cable
  // torque balanced by the tail rotor is not an equilibrium, so settle first.
  StateVector x = hover.x;
  Log log;
  log.source = "other_plant";
  log.measured = ParseStateColumns("alpha_v,alpha_h,dalpha_v,dalpha_h,omega_m,omega_t");
  std::mt19937_64 rng(seed ^ 0x2545F4914F6CDD1DULL);
  std::normal_distribution<double> normal(0, 1);
  const int sub = 10;
  auto step = [&](const InputVector& u, double h) {
    StateVector k1, k2, k3, k4;
    EXPECT_TRUE(f(x, u, &k1));
    EXPECT_TRUE(f(x + 0.5 * h * k1, u, &k2));
    EXPECT_TRUE(f(x + 0.5 * h * k2, u, &k3));
    EXPECT_TRUE(f(x + h * k3, u, &k4));
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  };
  for (int k = 0; k < 2000; ++k) step(hover.u, 0.001);  // 2 s to settle
  for (size_t k = 0; k < seq.t.size(); ++k) {
    StateVector y = x;
    for (int i = 0; i < kNx; ++i) y(i) += noise * NoiseScale(i) * normal(rng);
    log.t.push_back(seq.t[k]);
    log.u.push_back(seq.u[k]);
    log.x.push_back(y);
    if (k + 1 == seq.t.size()) break;
    const double h = (seq.t[k + 1] - seq.t[k]) / sub;
    for (int s = 0; s < sub; ++s) step(seq.u[k], h);
  }
  return log;
}

constexpr double kStiffCable = 0.2;  // kc3 [N m / rad^3]

IdentifyResult FitOtherPlant(double kc3) {
  const Parameters truth = Truth();
  std::vector<IdentifyLog> train = {
      {"ms", OtherPlantLog(truth, kc3, ExcitationType::kMultisine, 1, 30.0, 0.001)},
      {"prbs", OtherPlantLog(truth, kc3, ExcitationType::kPrbs, 2, 30.0, 0.001)}};
  IdentifyOptions o;
  o.fit.num_threads = 2;
  o.validate_training = true;
  return Identify(train, {}, truth, ParameterSpec::Default(), o);
}

// Logs of trms's own model: every channel passes the residual tests.
TEST(ResidualTests, PassOnLogsOfTrmsOwnModel) {
  const IdentifyResult r = FitOtherPlant(0.0);
  ASSERT_TRUE(r.ok) << r.message;
  ASSERT_EQ(r.residual_tests.size(), 2u);
  for (const LogResidualTests& lt : r.residual_tests) {
    EXPECT_EQ(lt.channels.size(), 6u);
    for (const ChannelResidualTest& t : lt.channels) {
      double worst = t.autocorrelation.max_abs;
      for (const Correlation& c : t.cross) worst = std::max(worst, c.max_abs);
      EXPECT_TRUE(t.pass) << lt.name << " " << StateName(t.channel) << ": max |r| " << worst
                          << " > " << t.band_simultaneous;
    }
  }
  EXPECT_TRUE(r.missed_channels.empty());
}

// The stiffening cable: the fit converges (trms's linear cable absorbs what
// it can), and the residual tests flag the yaw, which the model misses.
TEST(ResidualTests, FlagTheYawOfAPlantWithAStiffeningCable) {
  const IdentifyResult r = FitOtherPlant(kStiffCable);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.fit.status, FitStatus::kConverged);
  const std::vector<int>& missed = r.missed_channels;
  EXPECT_NE(std::find(missed.begin(), missed.end(), kAlphaH), missed.end());
  std::string names;
  for (int c : missed) names += std::string(" ") + StateName(c);
  // The pitch channels are not what the model misses.
  EXPECT_EQ(std::find(missed.begin(), missed.end(), kAlphaV), missed.end()) << names;
  std::printf("stiffening cable: s^2 = %.3g, missed channels:%s\n", r.fit.residual_variance,
              names.c_str());
}

// ---------------------------------------------------------------------------
// 10 Hz logs: angles only, inputs held for 0.1 s, RK4 with 10 substeps.
TEST(TenHertz, AnglesOnlyLogsFitAndPredict) {
  const Parameters truth = Truth();
  const double seconds = trms::testing::LogSeconds(60.0, 30.0);
  auto make = [&](ExcitationType type, uint64_t seed) {
    const Equilibrium hover = ComputeEquilibrium(truth, 0, 0);
    ExcitationOptions eo;
    eo.type = type;
    eo.duration = seconds;
    eo.dt = 0.1;
    eo.seed = seed;
    ExperimentOptions xo;
    xo.noise_sigma = 0.001;
    xo.noise_seed = seed;
    xo.columns = ParseStateColumns("alpha_v,alpha_h");
    return SimulateExperiment(truth, hover.x, InputsFromExcitation(MakeExcitation(hover.u, eo)), xo);
  };
  std::vector<IdentifyLog> train = {{"ms10", make(ExcitationType::kMultisine, 1)},
                                    {"prbs10", make(ExcitationType::kPrbs, 2)}};
  std::vector<IdentifyLog> held = {{"chirp10", make(ExcitationType::kChirp, 3)}};
  Parameters start = truth;
  for (int i : ParameterSpec::Default().FreeIndices()) start[i] *= 1.1;
  IdentifyOptions o;
  o.fit.num_threads = 2;
  o.fit.substeps = 10;
  o.fit.segment_seconds = 2.0;
  o.auto_fix = true;
  const IdentifyResult r = Identify(train, held, start, ParameterSpec::Default(), o);
  ASSERT_TRUE(r.ok) << r.message;
  const LogValidation& v = r.validation.back();
  ASSERT_TRUE(v.prediction.ok) << v.prediction.message;
  EXPECT_EQ(v.prediction.window_starts.size(), static_cast<size_t>(seconds));
  const auto fit = ByChannel(v.prediction.scores);
  EXPECT_GE(fit.at(kAlphaV), 95.0);
  EXPECT_GE(fit.at(kAlphaH), 95.0);
  std::printf("10 Hz angles only: s^2 %.3f, 1 s prediction alpha_v %.2f %%, alpha_h %.2f %%\n",
              r.fit.residual_variance, fit.at(kAlphaV), fit.at(kAlphaH));
}

// ---------------------------------------------------------------------------
// Encoder angles: 2048 counts per revolution

TEST(Quantization, CombinedNoiseLevel) {
  const double q = 0.00307;
  EXPECT_DOUBLE_EQ(CombinedNoiseLevel(0.001, 0.5, q), std::sqrt(1e-6 + q * q / 12));
  EXPECT_DOUBLE_EQ(CombinedNoiseLevel(0, 0.002, q), 0.002);        // the estimate above q/sqrt 12
  EXPECT_DOUBLE_EQ(CombinedNoiseLevel(0, 1e-5, q), q / std::sqrt(12.0));  // floor
  EXPECT_DOUBLE_EQ(CombinedNoiseLevel(0.001, 0, 0), 0.001);
}

// Angles quantised to encoder counts on top of the sensor noise: with the
// quantisation in the noise model the weighted residuals are at the noise
// level (s^2 ~ 1); without it the angles' weights are too large.
TEST(Quantization, EncoderAnglesFitAtTheNoiseLevelWithTheQuantisationModel) {
  const Parameters truth = Truth();
  const double q = 2 * M_PI / 2048;
  std::vector<Log> logs;
  for (uint64_t seed : {1u, 2u}) {
    const Equilibrium hover = ComputeEquilibrium(truth, 0, 0);
    ExcitationOptions eo;
    eo.type = seed == 1 ? ExcitationType::kMultisine : ExcitationType::kPrbs;
    eo.duration = 20;
    eo.seed = seed;
    ExperimentOptions xo;
    xo.noise_sigma = 0.001;
    xo.noise_seed = seed;
    Log log = SimulateExperiment(truth, hover.x, InputsFromExcitation(MakeExcitation(hover.u, eo)), xo);
    for (StateVector& x : log.x) {
      for (int c : {kAlphaV, kAlphaH}) x(c) = q * std::round(x(c) / q);
    }
    logs.push_back(log);
  }
  FitOptions o;
  o.num_threads = 2;
  for (int c = 0; c < kNx; ++c) o.noise_sigma[c] = 0.001 * NoiseScale(c);
  const std::vector<FitLog> fl = {{"a", &logs[0]}, {"b", &logs[1]}};
  const FitResult plain = FitParameters(fl, truth, ParameterSpec::Default(), o);
  o.quantization[kAlphaV] = o.quantization[kAlphaH] = q;
  const FitResult quant = FitParameters(fl, truth, ParameterSpec::Default(), o);
  ASSERT_TRUE(plain.ok()) << plain.message;
  ASSERT_TRUE(quant.ok()) << quant.message;
  EXPECT_DOUBLE_EQ(quant.logs[0].sigma[kAlphaV], std::sqrt(1e-6 + q * q / 12));
  EXPECT_DOUBLE_EQ(quant.logs[0].sigma[kDAlphaV], 0.01);
  EXPECT_NEAR(quant.residual_variance, 1.0, 0.1);
  EXPECT_GT(plain.residual_variance, 1.15);
  std::printf("s^2 with the quantisation model %.4f, without %.4f\n", quant.residual_variance,
              plain.residual_variance);
  // A quantisation step for a channel no log has is bad input.
  FitOptions bad = o;
  bad.quantization[kOmegaM] = 1.0;
  Log angles = logs[0];
  angles.measured = ParseStateColumns("alpha_v,alpha_h");
  EXPECT_THROW(FitParameters({{"angles", &angles}}, truth, ParameterSpec::Default(), bad),
               InputError);
}

}  // namespace
}  // namespace prediction_test
}  // namespace trms
