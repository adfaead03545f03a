// The equation-error cost of `--init auto` (initial_estimate.cc): the
// weighted acceleration errors w_r (a_{k,r} - f_acc,r(x_k, u_k, d_k, p)) of a
// chunk of smoothed samples (the acceleration form), or their torque form
// w_r (M(q_k) (a_k - f_acc))_r = w_r (M a_k - rhs)_r, rhs = I - N (model.h
// TrmsModel::Sides), which is linear in all constants but kg kfv, Cc ah0.
//
// Coordinates: p_i = scale_i exp(theta_i) for a positive parameter
// (log_scale_i), p_i = scale_i theta_i for a signed one; theta holds all
// kNumParameters (the fixed ones, !free, held by the caller's SubsetManifold:
// their Jacobian columns are 0, and the Jet carries only the free ones).
//
// Why not ceres::AutoDiffCostFunction of the model (as before): a Jet of all
// 37 constants carried through the Cholesky solve of M a = rhs took ~20 us a
// sample, and the regression evaluates ~3000 samples some 60 times. Here the
// residual is the model in doubles, and the Jacobian is autodiff (ceres::Jet)
// of the two sides only, g(p) = M(p) a - rhs(p) at a fixed a (no solve, the
// cheap part of the model), with, for the acceleration form, the implicit
// function theorem on M f_acc = rhs:
//   d f_acc / d p = -M^-1 dg/dp at a = f_acc,   so  d(a - f_acc)/dp = M^-1 dg/dp,
// one 4 x 4 solve in doubles per sample. The torque form's Jacobian is dg/dp
// at the sample's a. Both equal the autodiff of the full model (tested in
// tests/identify/equation_error_test.cc).
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include <ceres/cost_function.h>
#include <Eigen/Core>

#include "trms/model.h"
#include "trms/parameters.h"

namespace trms {

// One sample of the regression: the smoothed state, its accelerations
// (ddalpha_v, ddalpha_h, domega_m, domega_t), the smoothed input and
// disturbance.
struct EquationErrorSample {
  StateVector x = StateVector::Zero();
  Eigen::Vector4d acc = Eigen::Vector4d::Zero();
  InputVector u = InputVector::Zero();
  DisturbanceVector d = DisturbanceVector::Zero();
};

class EquationErrorCost : public ceres::CostFunction {
 public:
  // `samples` must outlive the cost function.
  EquationErrorCost(const EquationErrorSample* samples, size_t count, const Parameters& base,
                    const std::array<double, kNumParameters>& scale,
                    const std::array<bool, kNumParameters>& log_scale,
                    const std::array<bool, kNumParameters>& free,
                    const std::array<double, 4>& weight, bool torque_form);

  // 4 residuals a sample; false (Ceres rejects the step) outside the physical
  // domain: an invalid parameter set or a sample where M is not positive
  // definite or the model not finite.
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  template <int N>
  bool Jacobian(const double* theta, const Parameters& p, double* jacobian) const;

  const EquationErrorSample* samples_;
  size_t count_;
  Parameters base_;
  std::array<double, kNumParameters> scale_;
  std::array<bool, kNumParameters> log_scale_;
  std::vector<int> free_index_;  // the free constants (`free`): the Jet's slots
  std::array<double, 4> weight_;
  bool torque_form_;
};

}  // namespace trms
