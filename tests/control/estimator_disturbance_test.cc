// The EKF's disturbance model (estimator keys `disturbance_model`,
// `disturbance_rate_noise`, estimator.h): the keys load, round-trip and are
// rejected naming file, line, key and value; the default is the random walk
// of before; the integrated random walk estimates fig4's disturbance sine
// (data/scenarios/encoders.yaml) and its rate, closer than the random walk.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "test_util.h"
#include "trms/closed_loop.h"
#include "trms/controller.h"
#include "trms/controller_config.h"
#include "trms/estimator.h"
#include "trms/tracking_validation.h"

namespace trms {
namespace estimator_disturbance_test {
namespace {

const char kBase[] =
    "type: rh_lqr\ndelta: 0.01\nQ: [1,1,1,1,1,1]\nR: [1,1]\nmu: 0.9\ngamma: 2\nR_min: 1\n"
    "R_max: 10\nmax_rescale: 10\nu_min: [-0.03,-0.01]\nu_max: [0.03,0.01]\nrcond_min: 1e-9\n"
    "estimator:\n  type: ekf\n  measured: [alpha_v, alpha_h]\n"
    "  process_noise: {alpha_v: 0, alpha_h: 0, dalpha_v: 0.1, dalpha_h: 0.1, omega_m: 1, omega_t: 1}\n"
    "  measurement_noise: {alpha_v: 1e-4, alpha_h: 1e-4}\n";

TEST(EkfDisturbanceModel, KeysLoadRoundTripAndRejectNamingFileLineKeyValue) {
  const testing::TempDir dir;
  // Absent: the random walk, no rate noise (the filter of before).
  const ControllerConfig rw = LoadControllerConfig(dir.Write("rw.yaml", kBase));
  EXPECT_EQ(rw.estimator.disturbance_model, DisturbanceModel::kRandomWalk);
  EXPECT_EQ(rw.estimator.disturbance_rate_noise, DisturbanceVector::Zero());
  const ControllerConfig irw = LoadControllerConfig(dir.Write(
      "irw.yaml", std::string(kBase) + "  disturbance_model: integrated_random_walk\n"
                                       "  disturbance_rate_noise: {d_v: 0.003, d_h: 0.0015}\n"));
  EXPECT_EQ(irw.estimator.disturbance_model, DisturbanceModel::kIntegratedRandomWalk);
  EXPECT_DOUBLE_EQ(irw.estimator.disturbance_rate_noise(0), 0.003);
  EXPECT_DOUBLE_EQ(irw.estimator.disturbance_rate_noise(1), 0.0015);
  const std::string saved = dir.File("saved.yaml");
  SaveControllerConfig(saved, irw);
  const ControllerConfig back = LoadControllerConfig(saved);
  EXPECT_EQ(back.estimator.disturbance_model, DisturbanceModel::kIntegratedRandomWalk);
  EXPECT_EQ(back.estimator.disturbance_rate_noise, irw.estimator.disturbance_rate_noise);
  // The random walk saves without the keys (files of before stay as they were).
  SaveControllerConfig(saved, rw);
  EXPECT_EQ(LoadControllerConfig(saved).estimator.disturbance_model, DisturbanceModel::kRandomWalk);

  auto error_of = [&](const std::string& extra) {
    const std::string path = dir.Write("bad.yaml", std::string(kBase) + extra);
    return testing::InputErrorOf([&] { LoadControllerConfig(path); });
  };
  const std::string e1 = error_of("  disturbance_model: sine\n");
  EXPECT_NE(e1.find("bad.yaml:18: estimator.disturbance_model = 'sine': unknown"), std::string::npos)
      << e1;
  const std::string e2 = error_of("  disturbance_rate_noise: {d_v: 0.003}\n");
  EXPECT_NE(e2.find("bad.yaml:18: estimator.disturbance_rate_noise: only with disturbance_model: "
                    "integrated_random_walk"),
            std::string::npos)
      << e2;
  const std::string e3 = error_of(
      "  disturbance_model: integrated_random_walk\n  disturbance_rate_noise: {d_v: -1}\n");
  EXPECT_NE(e3.find("bad.yaml:19: estimator.disturbance_rate_noise.d_v = -1: must be in [0, 1e6]"),
            std::string::npos)
      << e3;
  const std::string e4 = error_of(
      "  disturbance_model: integrated_random_walk\n  disturbance_rate_noise: {d_x: 1}\n");
  EXPECT_NE(e4.find("d_x"), std::string::npos) << e4;
  // The struct's own check (IsValid) names the key too.
  ControllerConfig c = rw;
  c.estimator.disturbance_rate_noise(1) = 0.01;
  std::string why;
  EXPECT_FALSE(c.IsValid(&why));
  EXPECT_NE(why.find("estimator.disturbance_rate_noise.d_h"), std::string::npos) << why;
}

struct DisturbanceEstimate {
  double rmse_d_v = 0;       // d^_v - d_v [N m]
  double rmse_rate_v = 0;    // d^_v' - d_v' [N m/s]
  double rms_rate_v = 0;     // d_v' [N m/s]
};

// The encoders loop (20 s) with `e`, then the same measurements replayed
// through a fresh controller (deterministic: the same estimates) to read d^
// and its rate after 5 s against the scenario's d_v = 0.004 sin(2 pi t / 7).
DisturbanceEstimate EstimateOnEncoders(const EstimatorConfig& e) {
  const Parameters p = NominalParameters();
  Scenario s = LoadScenario(testing::SourcePath("data/scenarios/encoders.yaml"));
  s.duration = 20;
  ControllerConfig cfg = LoadControllerConfig(testing::SourcePath("data/controllers/encoders.yaml"));
  cfg.estimator = e;
  auto recorder = MakeController(cfg, p);
  const ClosedLoopResult r = RunClosedLoop(s, p, *recorder);
  EXPECT_TRUE(r.ok()) << r.message;
  auto c = MakeController(cfg, p);
  c->ResetWithEstimate(r.x[0]);
  const double w = 2 * M_PI / 7;
  DisturbanceEstimate out;
  long n = 0;
  for (size_t k = 0; k < r.size(); ++k) {
    const ReferenceSample ref = s.ReferenceTrajectory(r.t[k], cfg.reference_filter);
    const InputVector u = c->StepMeasured(r.t[k], c->estimator().Select(r.x_measured[k]), r.w[k],
                                          r.w[k > 0 ? k - 1 : 0], ref);
    EXPECT_LT((u - r.u[k]).norm(), 1e-12);  // the replay is the loop's controller
    if (r.t[k] < 5) continue;
    // x_hat_updated is this sample's estimate; d^ after Predict is the next
    // sample's, compared with d there.
    const double t1 = r.t[k] + cfg.delta;
    const double dv = 0.004 * std::sin(w * t1), rate = 0.004 * w * std::cos(w * t1);
    out.rmse_d_v += std::pow(c->estimator().d_hat()(0) - dv, 2);
    out.rmse_rate_v += std::pow(c->estimator().d_rate_hat()(0) - rate, 2);
    out.rms_rate_v += rate * rate;
    ++n;
  }
  out.rmse_d_v = std::sqrt(out.rmse_d_v / n);
  out.rmse_rate_v = std::sqrt(out.rmse_rate_v / n);
  out.rms_rate_v = std::sqrt(out.rms_rate_v / n);
  return out;
}

TEST(EkfDisturbanceModel, IntegratedRandomWalkFollowsTheSineAndItsRate) {
  const EstimatorConfig irw =
      LoadControllerConfig(testing::SourcePath("data/controllers/encoders.yaml")).estimator;
  ASSERT_EQ(irw.disturbance_model, DisturbanceModel::kIntegratedRandomWalk);
  EstimatorConfig rw = irw;  // the file's random walk of before
  rw.disturbance_model = DisturbanceModel::kRandomWalk;
  rw.disturbance_rate_noise.setZero();
  rw.process_noise(kNx) = 0.002;
  rw.process_noise(kNx + 1) = 0.001;
  const DisturbanceEstimate a = EstimateOnEncoders(irw), b = EstimateOnEncoders(rw);
  std::printf("  d_v RMSE after 5 s: integrated random walk %.3g, random walk %.3g N m; "
              "rate RMSE %.3g of rms %.3g N m/s\n",
              a.rmse_d_v, b.rmse_d_v, a.rmse_rate_v, a.rms_rate_v);
  EXPECT_LT(a.rmse_d_v, b.rmse_d_v);
  // The rate is estimated (the random walk's stays 0: its error is d_v'
  // itself); measured 0.52 of d_v''s rms.
  EXPECT_LT(a.rmse_rate_v, 0.6 * a.rms_rate_v);
  EXPECT_DOUBLE_EQ(b.rmse_rate_v, b.rms_rate_v);
}

}  // namespace
}  // namespace estimator_disturbance_test
}  // namespace trms
