// The controller's EKF (estimator.h): its file keys, its estimate on fig4 with
// encoder quantisation (RMSE of x^ vs the plant's state per channel), the
// tuned controller with the EKF against the full-state one, and a Step that
// allocates nothing.
#include "trms/estimator.h"

#include <cmath>
#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>

#include "heap_counter.h"
#include "test_util.h"
#include "trms/closed_loop.h"
#include "trms/controller.h"
#include "trms/metrics.h"
#include "trms/tracking_validation.h"
#include "trms/tuning.h"
#include "trms/validation_report.h"

namespace trms {
namespace estimator_test {
namespace {

ControllerConfig Encoders() {
  return LoadControllerConfig(testing::SourcePath("data/controllers/encoders.yaml"));
}

// RMSE of w - y per axis for t >= t_from.
OutputVector TrackingRmse(const ClosedLoopResult& r, double t_from) {
  OutputVector sum = OutputVector::Zero();
  long n = 0;
  for (size_t k = 0; k < r.size(); ++k) {
    if (r.t[k] < t_from - 1e-9) continue;
    sum += (r.w[k] - r.y[k]).cwiseAbs2();
    ++n;
  }
  return (sum / static_cast<double>(n)).cwiseSqrt();
}

TEST(EstimatorConfig, LoadsTheShippedFileAndRoundTrips) {
  const ControllerConfig c = Encoders();
  ASSERT_EQ(c.estimator.type, EstimatorType::kEkf);
  ASSERT_EQ(c.estimator.measured, (std::vector<int>{kAlphaV, kAlphaH}));
  EXPECT_DOUBLE_EQ(c.estimator.measurement_noise(kAlphaV), 1e-4);
  // d_v, d_h as integrated random walks: no noise on d itself, on its rate.
  EXPECT_DOUBLE_EQ(c.estimator.process_noise(kNx), 0);
  EXPECT_EQ(c.estimator.disturbance_model, DisturbanceModel::kIntegratedRandomWalk);
  EXPECT_DOUBLE_EQ(c.estimator.disturbance_rate_noise(0), 0.003);
  // The quantised update with the encoders' step (2048 counts/rev).
  EXPECT_DOUBLE_EQ(c.estimator.quantization_step(kAlphaV), 2 * M_PI / 2048);
  EXPECT_DOUBLE_EQ(c.estimator.quantization_step(kAlphaH), 2 * M_PI / 2048);
  const testing::TempDir dir;
  const std::string path = dir.File("enc.yaml");
  SaveControllerConfig(path, c);
  const ControllerConfig back = LoadControllerConfig(path);
  EXPECT_EQ(back.estimator.measured, c.estimator.measured);
  EXPECT_EQ(back.estimator.process_noise, c.estimator.process_noise);
  EXPECT_EQ(back.estimator.measurement_noise, c.estimator.measurement_noise);
  EXPECT_EQ(back.estimator.initial_std, c.estimator.initial_std);
  EXPECT_EQ(back.estimator.quantization_step, c.estimator.quantization_step);
  EXPECT_EQ(back.estimator.disturbance_model, c.estimator.disturbance_model);
  EXPECT_EQ(back.estimator.disturbance_rate_noise, c.estimator.disturbance_rate_noise);
  // No estimator key: none (today's full-state controller).
  EXPECT_FALSE(LoadControllerConfig(testing::SourcePath("data/controllers/default.yaml"))
                   .estimator.enabled());
}

TEST(EstimatorConfig, RejectsBadKeysNamingThem) {
  const std::string base =
      "type: rh_lqr\ndelta: 0.01\nQ: [1,1,1,1,1,1]\nR: [1,1]\nmu: 0.9\ngamma: 2\nR_min: 1\n"
      "R_max: 10\nmax_rescale: 10\nu_min: [-0.03,-0.01]\nu_max: [0.03,0.01]\nrcond_min: 1e-9\n";
  const std::string pn =
      "process_noise: {alpha_v: 0, alpha_h: 0, dalpha_v: 0.1, dalpha_h: 0.1, omega_m: 1, omega_t: 1}";
  const testing::TempDir dir;
  auto error_of = [&](const std::string& est) {
    const std::string path = dir.Write("bad_est.yaml", base + est);
    return testing::InputErrorOf([&] { LoadControllerConfig(path); });
  };
  EXPECT_NE(error_of("estimator: {type: ukf}").find("estimator.type = 'ukf'"), std::string::npos);
  EXPECT_NE(error_of("estimator: {type: ekf, measured: [alpha_v, pitch], " + pn +
                     ", measurement_noise: {alpha_v: 1}}")
                .find("unknown channel 'pitch'"),
            std::string::npos);
  EXPECT_NE(error_of("estimator: {type: ekf, measured: [alpha_v], " + pn +
                     ", measurement_noise: {alpha_v: 0}}")
                .find("estimator.measurement_noise.alpha_v = 0"),
            std::string::npos);
  EXPECT_NE(error_of("estimator: {type: ekf, measured: [alpha_v], " + pn + "}")
                .find("missing keys: measurement_noise"),
            std::string::npos);
  EXPECT_NE(error_of("estimator: {type: ekf, measured: [alpha_v], gain: 1, " + pn +
                     ", measurement_noise: {alpha_v: 1}}")
                .find("gain"),
            std::string::npos);
  EXPECT_NE(error_of("estimator: {type: ekf, measured: [alpha_v], process_noise: {alpha_v: 1}, "
                     "measurement_noise: {alpha_v: 1}}")
                .find("missing alpha_h"),
            std::string::npos);
}

// fig4 with the encoders' quantisation (data/scenarios/encoders.yaml), 30 s:
// the EKF's estimate per channel, and the controller on it within 1.5x of the
// same controller on the full state, on both axes.
TEST(Ekf, TracksFig4FromQuantisedEncodersWithin1p5xOfFullState) {
  const Parameters p = NominalParameters();
  Scenario s = LoadScenario(testing::SourcePath("data/scenarios/encoders.yaml"));
  s.duration = 30;
  const ControllerConfig with_ekf = Encoders();
  ControllerConfig full = with_ekf;
  full.estimator = EstimatorConfig();
  auto c_ekf = MakeController(with_ekf, p);
  auto c_full = MakeController(full, p);
  ASSERT_TRUE(c_ekf->has_estimator());
  ASSERT_FALSE(c_full->has_estimator());
  const ClosedLoopResult r_ekf = RunClosedLoop(s, p, *c_ekf);
  const ClosedLoopResult r_full = RunClosedLoop(s, p, *c_full);
  ASSERT_TRUE(r_ekf.ok()) << r_ekf.message;
  ASSERT_TRUE(r_full.ok()) << r_full.message;
  ASSERT_EQ(r_ekf.x_hat.size(), r_ekf.size());
  EXPECT_TRUE(r_full.x_hat.empty());
  // The controller saw the quantised angles: multiples of 2 pi/2048.
  const double q = 2 * M_PI / 2048;
  for (size_t k = 0; k < r_ekf.size(); k += 97) {
    EXPECT_NEAR(r_ekf.x_measured[k](0) / q, std::round(r_ekf.x_measured[k](0) / q), 1e-6);
  }
  const StateVector est = EstimationRmse(r_ekf, s.transient);
  const OutputVector e_ekf = TrackingRmse(r_ekf, s.transient);
  const OutputVector e_full = TrackingRmse(r_full, s.transient);
  std::printf("  estimation RMSE after %g s:", s.transient);
  for (int i = 0; i < kNx; ++i) std::printf(" %s %.3g", StateName(i), est(i));
  std::printf("\n  tracking RMSE after transient: ekf %.4g / %.4g rad, full state %.4g / %.4g rad "
              "(ratio %.3g / %.3g)\n",
              e_ekf(0), e_ekf(1), e_full(0), e_full(1), e_ekf(0) / e_full(0), e_ekf(1) / e_full(1));
  // The estimate: the angles below the encoder step, the rates below 0.02 rad/s.
  EXPECT_LT(est(kAlphaV), q);
  EXPECT_LT(est(kAlphaH), q);
  EXPECT_LT(est(kDAlphaV), 0.02);
  EXPECT_LT(est(kDAlphaH), 0.02);
  EXPECT_LE(e_ekf(0), 1.5 * e_full(0));
  EXPECT_LE(e_ekf(1), 1.5 * e_full(1));
}

// A mismatched measurement section is an input error naming both keys.
TEST(Ekf, ClosedLoopRejectsOtherChannels) {
  const Parameters p = NominalParameters();
  Scenario s = LoadScenario(testing::SourcePath("data/scenarios/encoders.yaml"));
  s.measurement.channels = {kAlphaH, kAlphaV};
  auto c = MakeController(Encoders(), p);
  const std::string e = testing::InputErrorOf([&] { RunClosedLoop(s, p, *c); });
  EXPECT_NE(e.find("measurement.channels = [alpha_h, alpha_v]"), std::string::npos) << e;
  EXPECT_NE(e.find("estimator.measured is [alpha_v, alpha_h]"), std::string::npos) << e;
}

// StepMeasured (EKF update, RH-LQR step on x^, EKF prediction) allocates
// nothing: replay 10 s of the encoders loop twice through a fresh controller.
TEST(Ekf, StepMeasuredAllocatesNothing) {
  if (!testing::HeapCounterAvailable()) GTEST_SKIP() << "heap counter off (sanitizer build)";
  const Parameters p = NominalParameters();
  Scenario s = LoadScenario(testing::SourcePath("data/scenarios/encoders.yaml"));
  s.duration = 10;
  const ControllerConfig cfg = Encoders();
  auto recorder = MakeController(cfg, p);
  const ClosedLoopResult r = RunClosedLoop(s, p, *recorder);
  ASSERT_TRUE(r.ok()) << r.message;
  auto c = MakeController(cfg, p);
  const MeasurementVector y0 = c->estimator().Select(r.x_measured[0]);
  double sink = 0;
  const long before = testing::HeapAllocations();
  for (int pass = 0; pass < 2; ++pass) {
    c->ResetWithEstimate(r.x[0]);
    for (size_t k = 0; k < r.size(); ++k) {
      MeasurementVector y = y0;
      y = c->estimator().Select(r.x_measured[k]);
      const ReferenceSample ref = s.ReferenceTrajectory(r.t[k], cfg.reference_filter);
      sink += c->StepMeasured(r.t[k], y, r.w[k], r.w[k > 0 ? k - 1 : 0], ref).sum();
    }
  }
  EXPECT_EQ(testing::HeapAllocations() - before, 0);
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_EQ(c->estimator().failures(), 0);
}

// The scenario's `measurement` section: keys, channels, quantisation.
TEST(ScenarioMeasurement, ParsesAndRejectsNamingTheKey) {
  const Scenario s = LoadScenario(testing::SourcePath("data/scenarios/encoders.yaml"));
  ASSERT_TRUE(s.measurement.enabled);
  EXPECT_EQ(s.measurement.channels, (std::vector<int>{kAlphaV, kAlphaH}));
  EXPECT_DOUBLE_EQ(s.measurement.step(kAlphaV), 2 * M_PI / 2048);
  EXPECT_EQ(s.measurement.step(kDAlphaV), 0);
  EXPECT_FALSE(LoadScenario(testing::SourcePath("data/scenarios/fig4.yaml")).measurement.enabled);
  const std::string base =
      "name: m\nduration: 1\nx0: [0,0,0,0,0,0]\nreference: {alpha_v: [{type: constant, value: 0}], "
      "alpha_h: [{type: constant, value: 0}]}\ndisturbance: {d_v: [{type: constant, value: 0}], "
      "d_h: [{type: constant, value: 0}]}\ntransient: 0\n";
  const testing::TempDir dir;
  auto error_of = [&](const std::string& m) {
    const std::string path = dir.Write("m.yaml", base + m);
    return testing::InputErrorOf([&] { LoadScenario(path); });
  };
  EXPECT_NE(error_of("measurement: {channels: [yaw]}").find("unknown channel 'yaw'"),
            std::string::npos);
  EXPECT_NE(error_of("measurement: {channels: [alpha_v], rate: 100}").find("rate"),
            std::string::npos);
  EXPECT_NE(error_of("measurement: {channels: [alpha_v], quantization: {counts_per_rev: 0.5}}")
                .find("measurement.quantization.counts_per_rev = 0.5"),
            std::string::npos);
  EXPECT_NE(error_of("measurement: {channels: [alpha_v], noise: {sigma: {alpha_h: 0.1}}}")
                .find("measurement.noise.sigma.alpha_h: not one of measurement.channels"),
            std::string::npos);
  EXPECT_NE(error_of("measurement: {channels: [omega_m], quantization: {counts_per_rev: 2048}}")
                .find("no angle"),
            std::string::npos);
  EXPECT_NE(error_of("noise: {sigma: 0.001}\nmeasurement: {channels: [alpha_v]}")
                .find("measurement.noise"),
            std::string::npos);
  const std::string ok = dir.Write(
      "ok.yaml", base + "measurement: {channels: [omega_m, alpha_v], noise: {sigma: {omega_m: 2}, "
                        "seed: 4}, quantization: {step: {omega_m: 0.5}}}");
  const Scenario m = LoadScenario(ok);
  EXPECT_EQ(m.measurement.channels, (std::vector<int>{kOmegaM, kAlphaV}));
  EXPECT_EQ(m.measurement.sigma(kOmegaM), 2);
  EXPECT_EQ(m.measurement.step(kOmegaM), 0.5);
  EXPECT_EQ(m.measurement.seed, 4u);
}

// `trms tune` with an estimator: its noise settings join the decision
// vector (log10, bounds from `tuning:` or around the start) and round-trip.
TEST(Ekf, NoiseSettingsAreTuned) {
  // encoders.yaml with random-walk disturbances (its file has d_v = d_h = 0
  // on d itself, and zero noises are not tuned).
  ControllerConfig start = Encoders();
  start.estimator.disturbance_model = DisturbanceModel::kRandomWalk;
  start.estimator.disturbance_rate_noise.setZero();
  start.estimator.process_noise(kNx) = 0.002;
  start.estimator.process_noise(kNx + 1) = 0.001;
  EXPECT_EQ(NumTuned(start), kNumTuned + kNz + 2);  // every process noise > 0, 2 channels
  EXPECT_EQ(NumTuned(DefaultControllerConfig()), kNumTuned);
  TuningBounds b;
  const testing::TempDir dir;
  const std::string text =
      "tuning:\n  process_noise: {d_v: [0.001, 0.02]}\n  measurement_noise: {alpha_h: [1e-4, 1e-2]}\n";
  const std::string path = dir.File("c.yaml");
  SaveControllerConfig(path, start);
  {
    std::ofstream(path, std::ios::app) << text;
  }
  LoadTuningBounds(path, &b);
  b.Resolve(start);
  std::string why;
  ASSERT_TRUE(b.IsValid(&why)) << why;
  EXPECT_DOUBLE_EQ(b.log10_process_noise_lower[kNx], std::log10(0.001));
  EXPECT_NEAR(b.log10_process_noise_upper[kDAlphaV], std::log10(0.003) + 2, 1e-12);
  EXPECT_DOUBLE_EQ(b.log10_measurement_noise_upper[kAlphaH], -2);
  const Eigen::VectorXd z = DecisionFromConfig(start, b);
  ASSERT_EQ(z.size(), NumTuned(start));
  const ControllerConfig back = ConfigFromDecision(start, b, z);
  for (int i = 0; i < kNz; ++i) {
    EXPECT_NEAR(back.estimator.process_noise(i) / start.estimator.process_noise(i), 1, 1e-12);
  }
  EXPECT_NEAR(back.estimator.measurement_noise(kAlphaV), 1e-4, 1e-15);
  EXPECT_EQ(back.estimator.quantization_step, start.estimator.quantization_step);
  // The upper corner reaches the bounds.
  const ControllerConfig top = ConfigFromDecision(start, b, Eigen::VectorXd::Ones(z.size()));
  EXPECT_NEAR(top.estimator.process_noise(kNx), 0.02, 1e-15);
  EXPECT_NEAR(top.estimator.measurement_noise(kAlphaH), 1e-2, 1e-15);
  EXPECT_TRUE(top.IsValid(&why)) << why;
  const std::string bad = dir.Write("bad.yaml", "type: rh_lqr\ntuning:\n  process_noise: {yaw: [1, 2]}\n");
  EXPECT_NE(testing::InputErrorOf([&] { LoadTuningBounds(bad, &b); })
                .find("tuning.process_noise.yaw: unknown channel"),
            std::string::npos);
}

// The shipped file's integrated random walk: d_v, d_h have no noise of their
// own (not tuned), their rates' noises are tuned, within a `tuning:` range
// keyed by d_v, d_h or 2 decades around the start's.
TEST(Ekf, DisturbanceRateNoiseIsTuned) {
  const ControllerConfig start = Encoders();
  ASSERT_EQ(start.estimator.disturbance_model, DisturbanceModel::kIntegratedRandomWalk);
  ASSERT_EQ(start.estimator.process_noise(kNx), 0);
  // 6 state noises, 2 rate noises, 2 measured channels.
  EXPECT_EQ(NumTuned(start), kNumTuned + kNx + kNd + 2);
  const testing::TempDir dir;
  const std::string path = dir.File("c.yaml");
  SaveControllerConfig(path, start);
  {
    std::ofstream(path, std::ios::app) << "tuning:\n  disturbance_rate_noise: {d_h: [1e-4, 0.01]}\n";
  }
  TuningBounds b;
  LoadTuningBounds(path, &b);
  b.Resolve(start);
  std::string why;
  ASSERT_TRUE(b.IsValid(&why)) << why;
  EXPECT_DOUBLE_EQ(b.log10_disturbance_rate_noise_lower[1], -4);
  EXPECT_NEAR(b.log10_disturbance_rate_noise_upper[0],
              std::log10(start.estimator.disturbance_rate_noise(0)) + 2, 1e-12);
  const Eigen::VectorXd z = DecisionFromConfig(start, b);
  ASSERT_EQ(z.size(), NumTuned(start));
  const ControllerConfig back = ConfigFromDecision(start, b, z);
  for (int i = 0; i < kNd; ++i) {
    EXPECT_NEAR(back.estimator.disturbance_rate_noise(i) / start.estimator.disturbance_rate_noise(i),
                1, 1e-12);
  }
  EXPECT_EQ(back.estimator.process_noise(kNx), 0);  // d itself stays noiseless
  const ControllerConfig top = ConfigFromDecision(start, b, Eigen::VectorXd::Ones(z.size()));
  EXPECT_NEAR(top.estimator.disturbance_rate_noise(1), 0.01, 1e-15);
  EXPECT_TRUE(top.IsValid(&why)) << why;
  const std::string bad =
      dir.Write("bad.yaml", "type: rh_lqr\ntuning:\n  disturbance_rate_noise: {alpha_v: [1, 2]}\n");
  EXPECT_NE(testing::InputErrorOf([&] { LoadTuningBounds(bad, &b); })
                .find("tuning.disturbance_rate_noise.alpha_v: unknown channel"),
            std::string::npos);
}

// A shipped scenario cut to 6 s (transient 3 s), for the validation tests.
Scenario ShortScenario(const std::string& name) {
  Scenario s = LoadScenario(testing::SourcePath("data/scenarios/" + name + ".yaml"));
  s.duration = 6;
  s.transient = 3;
  return s;
}

// trms validate: on a scenario with `measurement`, a controller with an
// estimator is reported beside itself on the full state, with its estimation
// RMSE; a scenario without one has no such entry.
TEST(Ekf, ValidationReportsTheFullStateBesideTheEstimator) {
  const Scenario enc = ShortScenario("encoders");
  const Scenario fig4 = ShortScenario("fig4");
  ValidationOptions o;
  o.threads = 1;
  const ValidationReport r = RunValidation(NominalParameters(), Encoders(), {enc, fig4}, o);
  ASSERT_EQ(r.scenarios.size(), 2u);
  const ScenarioValidation& e = r.scenarios[0];
  EXPECT_EQ(e.full_state.run.controller, kFullStateControllerName);
  EXPECT_FALSE(e.full_state.run.has_estimate);
  ASSERT_TRUE(e.tested.run.has_estimate);
  EXPECT_GT(e.tested.run.estimation_rmse(kAlphaV), 0);
  EXPECT_LT(e.tested.run.estimation_rmse(kAlphaV), 2 * M_PI / 2048);
  EXPECT_TRUE(r.scenarios[1].full_state.run.controller.empty());
  // fig4 has no measurement: the estimator gets the exact angles.
  EXPECT_TRUE(r.scenarios[1].tested.run.has_estimate);
  const auto j = ValidationReportToJson(r);
  const auto& js = j["scenarios"]["encoders"];
  ASSERT_TRUE(js.contains("rh_lqr_full_state"));
  EXPECT_FALSE(js["rh_lqr_full_state"].contains("estimation_rmse"));
  EXPECT_DOUBLE_EQ(js["rh_lqr"]["estimation_rmse"]["alpha_v"].get<double>(),
                   e.tested.run.estimation_rmse(kAlphaV));
  EXPECT_FALSE(j["scenarios"]["fig4"].contains("rh_lqr_full_state"));
}

// ValidationOptions::estimator: a full-state controller runs that estimator
// on the scenario with `measurement` only (and is reported beside its
// full-state self there), and on the full state elsewhere.
TEST(Ekf, ValidationGivesAFullStateControllerTheEstimatorOnMeasuredScenarios) {
  const Scenario enc = ShortScenario("encoders");
  const Scenario fig4 = ShortScenario("fig4");
  ControllerConfig full = Encoders();
  full.estimator = EstimatorConfig();
  ValidationOptions o;
  o.threads = 1;
  o.estimator = Encoders().estimator;
  o.estimator_source = "encoders.yaml";
  const ValidationReport r = RunValidation(NominalParameters(), full, {enc, fig4}, o);
  ASSERT_EQ(r.scenarios.size(), 2u);
  const ScenarioValidation& e = r.scenarios[0];
  ASSERT_TRUE(e.tested.run.has_estimate);
  EXPECT_EQ(e.full_state.run.controller, kFullStateControllerName);
  EXPECT_FALSE(e.full_state.run.has_estimate);
  // The encoders run with the estimator equals that of the file with it.
  ValidationOptions plain;
  plain.threads = 1;
  const ValidationReport with_file = RunValidation(NominalParameters(), Encoders(), {enc}, plain);
  EXPECT_EQ(*MetricValue(e.tested.run, "rmse_after_transient", "alpha_v"),
            *MetricValue(with_file.scenarios[0].tested.run, "rmse_after_transient", "alpha_v"));
  // fig4 (no measurement) runs on the full state: no estimate, no extra entry.
  EXPECT_FALSE(r.scenarios[1].tested.run.has_estimate);
  EXPECT_TRUE(r.scenarios[1].full_state.run.controller.empty());
  EXPECT_EQ(ValidationReportToJson(r)["estimator"], "encoders.yaml");
}

}  // namespace
}  // namespace estimator_test
}  // namespace trms
