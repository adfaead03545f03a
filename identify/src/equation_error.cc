#include "equation_error.h"

#include <algorithm>
#include <cmath>

#include <ceres/jet.h>
#include <Eigen/Cholesky>

namespace trms {

EquationErrorCost::EquationErrorCost(const EquationErrorSample* samples, size_t count,
                                     const Parameters& base,
                                     const std::array<double, kNumParameters>& scale,
                                     const std::array<bool, kNumParameters>& log_scale,
                                     const std::array<bool, kNumParameters>& free,
                                     const std::array<double, 4>& weight, bool torque_form)
    : samples_(samples), count_(count), base_(base), scale_(scale), log_scale_(log_scale),
      weight_(weight), torque_form_(torque_form) {
  for (int i = 0; i < kNumParameters; ++i) {
    if (free[i]) free_index_.push_back(i);
  }
  set_num_residuals(static_cast<int>(4 * count));
  mutable_parameter_block_sizes()->push_back(kNumParameters);
}

namespace {

// Jet slots: free constant free_index[j] is derivative j; fixed constants are
// constant Jets (their Jacobian columns are 0: the SubsetManifold holds them).
template <int N>
void EquationErrorJacobian(const EquationErrorSample& s, const Eigen::Vector4d& a,
                           const ParameterSet<ceres::Jet<double, N>>& pj,
                           const std::vector<int>& free_index, const std::array<double, 4>& weight,
                           bool torque_form, double* jacobian) {
  using Jet = ceres::Jet<double, N>;
  Jet xj[kNx], uj[kNu], dj[kNd];
  for (int i = 0; i < kNx; ++i) xj[i] = Jet(s.x(i));
  for (int j = 0; j < kNu; ++j) uj[j] = Jet(s.u(j));
  for (int j = 0; j < kNd; ++j) dj[j] = Jet(s.d(j));
  Eigen::Matrix<Jet, 4, 4> Mj;
  Eigen::Matrix<Jet, 4, 1> rhs;
  Jet ratio2;
  TrmsModel().Sides(xj, uj, dj, pj, &Mj, &rhs, &ratio2);
  // dg/dtheta, g = M a - rhs.
  Eigen::Matrix<double, 4, N> G;
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r) {
    Jet g = -rhs(r);
    for (int c = 0; c < 4; ++c) {
      g += Mj(r, c) * a(c);
      M(r, c) = Mj(r, c).a;
    }
    G.row(r) = g.v.transpose();
  }
  // d(a - f_acc)/dtheta = M^-1 dg/dtheta (M is SPD here: the model solved it).
  if (!torque_form) G = M.llt().solve(G).eval();
  for (int r = 0; r < 4; ++r) {
    double* row = jacobian + r * kNumParameters;
    std::fill(row, row + kNumParameters, 0.0);
    for (size_t j = 0; j < free_index.size(); ++j) row[free_index[j]] = weight[r] * G(r, static_cast<int>(j));
  }
}

}  // namespace

bool EquationErrorCost::Evaluate(double const* const* parameters, double* residuals,
                                 double** jacobians) const {
  const double* theta = parameters[0];
  Parameters p;
  p.structure = base_.structure;
  for (int i = 0; i < kNumParameters; ++i) {
    p[i] = log_scale_[i] ? scale_[i] * std::exp(theta[i]) : scale_[i] * theta[i];
  }
  // Outside the physical domain (M not positive definite at some pitch):
  // Ceres rejects the step, so the start is always a valid parameter set.
  if (!ValidateParameters(p).empty()) return false;
  const TrmsModel model;
  for (size_t k = 0; k < count_; ++k) {
    const EquationErrorSample& s = samples_[k];
    double x[kNx], u[kNu], d[kNd], xdot[kNx];
    for (int i = 0; i < kNx; ++i) x[i] = s.x(i);
    for (int j = 0; j < kNu; ++j) u[j] = s.u(j);
    for (int j = 0; j < kNd; ++j) d[j] = s.d(j);
    if (!model(x, u, d, p, xdot)) return false;
    const Eigen::Vector4d f = Eigen::Map<const Eigen::Vector4d>(xdot + 2);
    Eigen::Vector4d e = s.acc - f;
    // M (a - f_acc) = M a - (I - N): linear in the constants.
    if (torque_form_) e = (MassMatrix(s.x(kAlphaV), p) * e).eval();
    for (int r = 0; r < 4; ++r) residuals[4 * k + r] = weight_[r] * e(r);
  }
  if (jacobians == nullptr || jacobians[0] == nullptr) return true;
  // The Jacobian: the Jet as small as the free constants allow.
  const size_t n = free_index_.size();
  if (n <= 8) return Jacobian<8>(theta, p, jacobians[0]);
  if (n <= 16) return Jacobian<16>(theta, p, jacobians[0]);
  if (n <= 24) return Jacobian<24>(theta, p, jacobians[0]);
  if (n <= 32) return Jacobian<32>(theta, p, jacobians[0]);
  return Jacobian<kNumParameters>(theta, p, jacobians[0]);
}

template <int N>
bool EquationErrorCost::Jacobian(const double* theta, const Parameters& p, double* jacobian) const {
  using Jet = ceres::Jet<double, N>;
  ParameterSet<Jet> pj;
  pj.structure = base_.structure;
  for (int i = 0; i < kNumParameters; ++i) pj[i] = Jet(p[i]);
  for (size_t j = 0; j < free_index_.size(); ++j) {
    const int i = free_index_[j];
    const Jet t(theta[i], static_cast<int>(j));
    pj[i] = log_scale_[i] ? Jet(scale_[i]) * exp(t) : Jet(scale_[i]) * t;
  }
  for (size_t k = 0; k < count_; ++k) {
    const EquationErrorSample& s = samples_[k];
    Eigen::Vector4d a = s.acc;
    if (!torque_form_) {
      double x[kNx], u[kNu], d[kNd], xdot[kNx];
      for (int i = 0; i < kNx; ++i) x[i] = s.x(i);
      for (int j = 0; j < kNu; ++j) u[j] = s.u(j);
      for (int j = 0; j < kNd; ++j) d[j] = s.d(j);
      if (!TrmsModel()(x, u, d, p, xdot)) return false;
      a = Eigen::Map<const Eigen::Vector4d>(xdot + 2);
    }
    EquationErrorJacobian<N>(s, a, pj, free_index_, weight_, torque_form_,
                             jacobian + 4 * k * kNumParameters);
  }
  return true;
}

}  // namespace trms
