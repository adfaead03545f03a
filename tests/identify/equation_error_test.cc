// The equation-error cost of `--init auto` (identify/src/equation_error.h):
// its residuals and Jacobian (autodiff of the model's two sides plus the
// implicit-function step through M a = rhs) against ceres::AutoDiffCostFunction
// of the whole model, the formulation it replaced, on random states of a
// volts-in rig with an asymmetric tail rotor turning both ways.
#include <cmath>
#include <random>
#include <vector>

#include <ceres/autodiff_cost_function.h>
#include <gtest/gtest.h>

// An internal header of the library (not installed), by its path.
#include "../../identify/src/equation_error.h"
#include "test_util.h"
#include "trms/model.h"
#include "trms/parameters.h"

namespace trms {
namespace equation_error_test {
namespace {

// The reference: the weighted errors w (a - f_acc) or w M (a - f_acc) of the
// full model in Jets of all constants.
struct Reference {
  const std::vector<EquationErrorSample>* samples;
  Parameters base;
  std::array<double, kNumParameters> scale;
  std::array<bool, kNumParameters> log_scale;
  std::array<double, 4> weight;
  bool torque_form;

  template <typename T>
  bool operator()(const T* theta, T* residuals) const {
    using std::exp;
    ParameterSet<T> p;
    p.structure = base.structure;
    for (int i = 0; i < kNumParameters; ++i) {
      p[i] = log_scale[i] ? T(scale[i]) * exp(theta[i]) : T(scale[i]) * theta[i];
    }
    for (size_t k = 0; k < samples->size(); ++k) {
      const EquationErrorSample& s = (*samples)[k];
      T x[kNx], u[kNu], d[kNd], xdot[kNx];
      for (int i = 0; i < kNx; ++i) x[i] = T(s.x(i));
      for (int j = 0; j < kNu; ++j) u[j] = T(s.u(j));
      for (int j = 0; j < kNd; ++j) d[j] = T(s.d(j));
      if (!TrmsModel()(x, u, d, p, xdot)) return false;
      Eigen::Matrix<T, 4, 1> e;
      for (int r = 0; r < 4; ++r) e(r) = T(s.acc(r)) - xdot[2 + r];
      if (torque_form) e = (MassMatrix(T(s.x(kAlphaV)), p) * e).eval();
      for (int r = 0; r < 4; ++r) residuals[4 * k + r] = T(weight[r]) * e(r);
    }
    return true;
  }
};

TEST(EquationError, JacobianEqualsAutodiffOfTheWholeModel) {
  Parameters truth = LoadParameters(testing::SourcePath("data/params/true_example.yaml"));
  truth.structure.input = InputKind::kVoltage;
  truth.kum = 0.018;
  truth.kut = 0.0036;
  truth.structure.negative[1] = true;  // kfh_neg: the tail rotor reverses
  truth[kKfhNeg] = 0.7 * truth[kKfh];
  ASSERT_TRUE(ValidateParameters(truth).empty());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-1, 1);
  std::vector<EquationErrorSample> samples(40);
  for (EquationErrorSample& s : samples) {
    s.x << 0.4 * uni(rng), 1.5 * uni(rng), 0.8 * uni(rng), 0.8 * uni(rng), 200 + 150 * uni(rng),
        250 * uni(rng);
    s.acc << 2 * uni(rng), 2 * uni(rng), 100 * uni(rng), 100 * uni(rng);
    s.u << 1 + uni(rng), 2 * uni(rng);
    s.d << 0.01 * uni(rng), 0.01 * uni(rng);
  }
  // Some constants fixed (a geometry one and a free-by-default one), some in
  // log coordinates, off the truth.
  std::array<bool, kNumParameters> free{};
  std::array<double, kNumParameters> scale{}, theta{};
  std::array<bool, kNumParameters> log_scale{};
  for (int i = 0; i < kNumParameters; ++i) {
    free[i] = truth.structure.IsActive(i) && i != kLm && i != kB2;
    scale[i] = std::abs(truth[i]) > 0 ? 1.3 * std::abs(truth[i]) : 1.0;
    log_scale[i] = truth[i] > 0 && i % 3 != 0;
    theta[i] = log_scale[i] ? std::log(truth[i] / scale[i]) + 0.05 * uni(rng)
                            : truth[i] / scale[i] * (1 + 0.05 * uni(rng));
  }
  const std::array<double, 4> weight = {3.0, 0.5, 0.01, 0.02};
  for (bool torque_form : {false, true}) {
    SCOPED_TRACE(torque_form ? "torque form" : "acceleration form");
    const EquationErrorCost cost(samples.data(), samples.size(), truth, scale, log_scale, free,
                                 weight, torque_form);
    ceres::AutoDiffCostFunction<Reference, ceres::DYNAMIC, kNumParameters> reference(
        new Reference{&samples, truth, scale, log_scale, weight, torque_form},
        static_cast<int>(4 * samples.size()));
    const int m = 4 * static_cast<int>(samples.size());
    ASSERT_EQ(cost.num_residuals(), m);
    std::vector<double> r(m), r_ref(m), J(m * kNumParameters), J_ref(m * kNumParameters);
    const double* params[] = {theta.data()};
    double* jac[] = {J.data()};
    double* jac_ref[] = {J_ref.data()};
    ASSERT_TRUE(cost.Evaluate(params, r.data(), jac));
    ASSERT_TRUE(reference.Evaluate(params, r_ref.data(), jac_ref));
    int nonzero = 0;
    for (int k = 0; k < m; ++k) {
      EXPECT_NEAR(r[k], r_ref[k], 1e-12 * (1 + std::abs(r_ref[k]))) << k;
      double row_max = 0;
      for (int i = 0; i < kNumParameters; ++i) row_max = std::max(row_max, std::abs(J_ref[k * kNumParameters + i]));
      for (int i = 0; i < kNumParameters; ++i) {
        const double want = free[i] ? J_ref[k * kNumParameters + i] : 0.0;
        EXPECT_NEAR(J[k * kNumParameters + i], want, 1e-9 * row_max)
            << "row " << k << " " << ParameterTable()[i].name;
        nonzero += J[k * kNumParameters + i] != 0;
      }
    }
    EXPECT_GT(nonzero, m);  // not a zero Jacobian
    // Residuals only (Ceres' trial steps) agree as well.
    std::vector<double> r_only(m);
    ASSERT_TRUE(cost.Evaluate(params, r_only.data(), nullptr));
    EXPECT_EQ(r_only, r);
  }
}

// Outside the physical domain (M not positive definite): the step is rejected.
TEST(EquationError, RejectsAnInvalidParameterSet) {
  const Parameters p = NominalParameters();
  std::vector<EquationErrorSample> samples(2);
  samples[0].x << 0.1, 0, 0, 0, 100, 50;
  samples[1].x << -0.2, 0.3, 0.1, 0, 150, -50;
  std::array<bool, kNumParameters> free{}, log_scale{};
  std::array<double, kNumParameters> scale{}, theta{};
  for (int i = 0; i < kNumParameters; ++i) {
    free[i] = p.structure.IsActive(i);
    scale[i] = 1;
    theta[i] = p[i];
  }
  const EquationErrorCost cost(samples.data(), samples.size(), p, scale, log_scale, free,
                               {1, 1, 1, 1}, true);
  std::vector<double> r(8), J(8 * kNumParameters);
  const double* params[] = {theta.data()};
  double* jac[] = {J.data()};
  EXPECT_TRUE(cost.Evaluate(params, r.data(), jac));
  theta[kA1] = -1;  // a1 < 0: M is not positive definite
  EXPECT_FALSE(cost.Evaluate(params, r.data(), jac));
}

}  // namespace
}  // namespace equation_error_test
}  // namespace trms
