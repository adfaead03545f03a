// The EKF's quantised measurement update (estimator key `quantization`,
// estimator.h): its file keys, its moments against the exact posterior of a
// normal prediction truncated to the encoder's cell (by quadrature), the
// fallback when the prediction lies far outside the cell, and the old
// Gaussian update when the key is absent.
#include <cmath>

#include <gtest/gtest.h>

#include "test_util.h"
#include "trms/controller_config.h"
#include "trms/estimator.h"
#include "trms/model.h"

namespace trms {
namespace estimator_quantized_test {
namespace {

constexpr double kStep = 2 * M_PI / 2048;

EstimatorConfig AnglesOnly(bool quantized) {
  EstimatorConfig e;
  e.type = EstimatorType::kEkf;
  e.measured = {kAlphaV, kAlphaH};
  e.process_noise << 1e-4, 1e-4, 0.003, 0.003, 0.3, 0.3, 0.002, 0.001;
  e.measurement_noise(kAlphaV) = e.measurement_noise(kAlphaH) = 1e-4;
  e.initial_std << 2e-3, 2e-3, 0.05, 0.05, 1, 1, 0.002, 0.002;
  if (quantized) e.quantization_step(kAlphaV) = e.quantization_step(kAlphaH) = kStep;
  return e;
}

// An EKF one prediction past x0 (so P couples the angles to the rates and d).
Ekf Predicted(const EstimatorConfig& e, const StateVector& x0) {
  const Parameters p = NominalParameters();
  Ekf ekf(e, p, 0.01);
  ekf.Reset(x0);
  const Equilibrium hover = ComputeEquilibrium(p, 0, 0);
  ekf.Predict(hover.u);
  return ekf;
}

TEST(EkfQuantized, FileKeysLoadRoundTripAndRejectNamingTheKey) {
  const std::string base =
      "type: rh_lqr\ndelta: 0.01\nQ: [1,1,1,1,1,1]\nR: [1,1]\nmu: 0.9\ngamma: 2\nR_min: 1\n"
      "R_max: 10\nmax_rescale: 10\nu_min: [-0.03,-0.01]\nu_max: [0.03,0.01]\nrcond_min: 1e-9\n"
      "estimator: {type: ekf, measured: [alpha_v, alpha_h], process_noise: {alpha_v: 0, alpha_h: 0, "
      "dalpha_v: 0.1, dalpha_h: 0.1, omega_m: 1, omega_t: 1}, measurement_noise: {alpha_v: 1e-4, "
      "alpha_h: 1e-4}";
  const testing::TempDir dir;
  const ControllerConfig c =
      LoadControllerConfig(dir.Write("q.yaml", base + ", quantization: {counts_per_rev: 2048}}\n"));
  EXPECT_DOUBLE_EQ(c.estimator.quantization_step(kAlphaV), kStep);
  EXPECT_DOUBLE_EQ(c.estimator.quantization_step(kAlphaH), kStep);
  EXPECT_EQ(c.estimator.quantization_step(kDAlphaV), 0);
  const std::string saved = dir.File("saved.yaml");
  SaveControllerConfig(saved, c);
  EXPECT_EQ(LoadControllerConfig(saved).estimator.quantization_step, c.estimator.quantization_step);
  // Absent: no quantisation (the Gaussian update).
  EXPECT_EQ(LoadControllerConfig(dir.Write("n.yaml", base + "}\n")).estimator.quantization_step,
            StateVector::Zero());
  auto error_of = [&](const std::string& q) {
    const std::string path = dir.Write("bad.yaml", base + ", quantization: " + q + "}\n");
    return testing::InputErrorOf([&] { LoadControllerConfig(path); });
  };
  EXPECT_NE(error_of("{counts_per_rev: 0.5}").find("estimator.quantization.counts_per_rev = 0.5"),
            std::string::npos);
  EXPECT_NE(error_of("{bits: 11}").find("bits"), std::string::npos);
  EXPECT_NE(error_of("{step: {omega_m: 0.5}}").find("estimator.quantization.step.omega_m: not a measured"),
            std::string::npos);
  EXPECT_NE(error_of("{step: {alpha_v: -1}}").find("estimator.quantization.step.alpha_v = -1"),
            std::string::npos);
  EXPECT_NE(error_of("{counts_per_rev: 2048, step: {alpha_v: 1e-3}}").find("not both"),
            std::string::npos);
}

// The update's moments equal those of the exact posterior: the prediction's
// normal of (alpha_v + v) truncated to the reported cell, integrated
// numerically, and the other states moved along their covariance with it.
TEST(EkfQuantized, UpdateMatchesTheTruncatedNormalPosterior) {
  StateVector x0 = StateVector::Zero();
  x0(kAlphaV) = 0.3 * kStep;  // inside the cell around 0, off its centre
  EstimatorConfig pitch_only = AnglesOnly(true);
  pitch_only.measured = {kAlphaV};
  Ekf ekf = Predicted(pitch_only, x0);
  const auto z0 = ekf.x_hat();
  const auto P0 = ekf.P();
  const double r2 = 1e-8;
  const double m = z0(kAlphaV), s = P0(kAlphaV, kAlphaV) + r2;
  ASSERT_GT(std::sqrt(s), 0.3 * kStep);  // a prior wider than the cell: truncation matters
  // Posterior of u = alpha_v + v on [-q/2, q/2] by the midpoint rule.
  const int n = 20000;
  double w0 = 0, w1 = 0, w2 = 0;
  for (int k = 0; k < n; ++k) {
    const double u = -0.5 * kStep + (k + 0.5) * kStep / n;
    const double w = std::exp(-0.5 * (u - m) * (u - m) / s);
    w0 += w;
    w1 += w * u;
    w2 += w * u * u;
  }
  const double mean = w1 / w0, var = w2 / w0 - mean * mean;
  MeasurementVector y(1);
  y << 0.0;
  ekf.Update(y);
  const double K_rate = P0(kDAlphaV, kAlphaV) / s;
  EXPECT_NEAR(ekf.x_hat()(kAlphaV), z0(kAlphaV) + P0(kAlphaV, kAlphaV) / s * (mean - m), 1e-3 * kStep);
  EXPECT_NEAR(ekf.x_hat()(kDAlphaV), z0(kDAlphaV) + K_rate * (mean - m),
              1e-3 * std::abs(K_rate * (mean - m)) + 1e-12);
  const double Pvv = P0(kAlphaV, kAlphaV);
  EXPECT_NEAR(ekf.P()(kAlphaV, kAlphaV), Pvv + Pvv * Pvv / (s * s) * (var - s), 1e-3 * var);
  // A cell can only narrow the estimate, below the uniform q^2/12 here.
  EXPECT_LT(ekf.P()(kAlphaV, kAlphaV), kStep * kStep / 12);
  EXPECT_LT(ekf.P()(kDAlphaV, kDAlphaV), P0(kDAlphaV, kDAlphaV));
}

// A prediction well inside its cell with a tight covariance stays where it is
// (the cell says nothing new); the Gaussian update of the same channel with
// the quantisation's variance q^2/12 pulls it towards the cell's centre.
TEST(EkfQuantized, KeepsATightPredictionInsideItsCell) {
  StateVector x0 = StateVector::Zero();
  x0(kAlphaV) = 0.3 * kStep;
  EstimatorConfig tight = AnglesOnly(true);
  tight.initial_std(kAlphaV) = 0.05 * kStep;
  tight.initial_std(kDAlphaV) = 1e-6;  // else one sample of rate spread widens alpha_v
  EstimatorConfig gaussian = tight;
  gaussian.quantization_step.setZero();
  gaussian.measurement_noise(kAlphaV) = gaussian.measurement_noise(kAlphaH) = kStep / std::sqrt(12.0);
  Ekf q = Predicted(tight, x0), g = Predicted(gaussian, x0);
  ASSERT_EQ(q.x_hat(), g.x_hat());
  MeasurementVector y(2);
  y << 0.0, 0.0;
  const double before = q.x_hat()(kAlphaV);
  q.Update(y);
  g.Update(y);
  EXPECT_LT(std::abs(q.x_hat()(kAlphaV) - before), 1e-4 * kStep);
  EXPECT_GT(std::abs(g.x_hat()(kAlphaV) - before), 0.005 * kStep);
  EXPECT_LT(g.x_hat()(kAlphaV), before);  // towards the centre 0
}

// A prediction many standard deviations outside the reported cell (the
// truncated mass underflows) falls back to the Gaussian update with
// r^2 + q^2/12: finite, and moved towards the measurement.
TEST(EkfQuantized, FarOutsideTheCellFallsBackToTheGaussianUpdate) {
  EstimatorConfig e = AnglesOnly(true);
  e.initial_std(kAlphaV) = 1e-5;
  Ekf ekf = Predicted(e, StateVector::Zero());
  MeasurementVector y(2);
  y << 20 * kStep, 0.0;
  const double before = ekf.x_hat()(kAlphaV);
  ekf.Update(y);
  ASSERT_TRUE(ekf.x_hat().allFinite());
  ASSERT_TRUE(ekf.P().allFinite());
  EXPECT_GT(ekf.x_hat()(kAlphaV), before);
  EXPECT_LT(ekf.x_hat()(kAlphaV), 20 * kStep);
  EXPECT_GT(ekf.P()(kAlphaV, kAlphaV), 0);
}

}  // namespace
}  // namespace estimator_quantized_test
}  // namespace trms
