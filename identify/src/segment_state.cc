// FitSegmentState (trms/shooting.h): one small dense Ceres solve per call.
#include <cmath>
#include <vector>

#include <ceres/ceres.h>
#include <Eigen/Cholesky>

#include "trms/errors.h"
#include "trms/shooting.h"

namespace trms {

namespace {

// The segment's measurement residuals as a function of its initial state
// alone: theta is never read, every parameter being a constant.
struct StateOnlyFunctor {
  explicit StateOnlyFunctor(const SegmentData& d) : segment(d) {}
  template <typename T>
  bool operator()(const T* s, T* residuals) const {
    const T* no_theta = nullptr;
    return segment(s, no_theta, residuals);
  }
  SegmentFunctor segment;
};

// The same with encoder offsets o (kMaxOffsets values; y_logged = x + o):
// the segment's residuals without the robust loss, o / sigma added to the
// rows of the offset channels, then the loss (as OffsetSegmentCost does for
// the fit).
constexpr int kMaxOffsets = 2;
struct StateOffsetFunctor {
  StateOffsetFunctor(const SegmentData& d, const std::array<int, kNx>& index)
      : segment(WithoutLoss(d)), data(d), offset_index(index) {}
  static SegmentData WithoutLoss(SegmentData d) {
    d.loss = LossType::kNone;
    return d;
  }
  template <typename T>
  bool operator()(const T* s, const T* o, T* residuals) const {
    const T* no_theta = nullptr;
    if (!segment(s, no_theta, residuals)) return false;
    int row = 0;
    for (int k = 0; k < data.NumMeasurementSamples(); ++k) {
      for (int c = 0; c < data.num_channels; ++c, ++row) {
        const int ch = data.channels[c];
        T r = residuals[row];
        if (offset_index[ch] >= 0) r += o[offset_index[ch]] * T(data.inv_sigma[ch]);
        residuals[row] = RobustResidual(r, data.loss, data.loss_scale);
      }
    }
    return true;
  }
  SegmentFunctor segment;
  SegmentData data;
  std::array<int, kNx> offset_index;
};

ceres::Solver::Options StateFitOptions(int max_iterations) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = max_iterations;
  so.logging_type = ceres::SILENT;
  so.function_tolerance = 1e-10;
  so.parameter_tolerance = 1e-10;
  return so;
}

void CheckStateOnly(const SegmentData& data) {
  TRMS_DEMAND(data.log != nullptr);
  TRMS_DEMAND(data.k_end > data.k_begin && data.k_end < data.log->size());
  TRMS_DEMAND(!data.continuity && data.NumResiduals() > 0);
  for (int i = 0; i < kNumParameters; ++i) TRMS_DEMAND(data.slot[i] < 0);
}

}  // namespace

SegmentStateFit FitSegmentState(const SegmentData& data, const StateVector& guess,
                                int max_iterations) {
  CheckStateOnly(data);
  SegmentStateFit out;
  out.x = guess;
  auto* cost = new ceres::AutoDiffCostFunction<StateOnlyFunctor, ceres::DYNAMIC, kNx>(
      new StateOnlyFunctor(data), data.NumMeasurementResiduals());
  ceres::Problem problem;
  double x[kNx];
  for (int i = 0; i < kNx; ++i) x[i] = guess(i);
  problem.AddResidualBlock(cost, nullptr, x);
  ceres::Solver::Summary summary;
  ceres::Solve(StateFitOptions(max_iterations), &problem, &summary);
  out.message = summary.message;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  for (int i = 0; i < kNx; ++i) out.x(i) = x[i];
  out.improved = summary.termination_type != ceres::FAILURE &&
                 summary.final_cost <= summary.initial_cost && !summary.iterations.empty() &&
                 out.x.allFinite();
  return out;
}

SegmentStateFit FitSegmentStateAndOffsets(const SegmentData& data, const StateVector& guess,
                                          const std::vector<int>& offset_channels,
                                          int max_iterations) {
  CheckStateOnly(data);
  TRMS_DEMAND(!offset_channels.empty() &&
              offset_channels.size() <= static_cast<size_t>(kMaxOffsets));
  std::array<int, kNx> index;
  index.fill(-1);
  for (size_t j = 0; j < offset_channels.size(); ++j) {
    index[offset_channels[j]] = static_cast<int>(j);
  }
  auto* cost = new ceres::AutoDiffCostFunction<StateOffsetFunctor, ceres::DYNAMIC, kNx, kMaxOffsets>(
      new StateOffsetFunctor(data, index), data.NumMeasurementResiduals());
  ceres::Problem problem;
  double x[kNx];
  double o[kMaxOffsets] = {0, 0};
  for (int i = 0; i < kNx; ++i) x[i] = guess(i);
  problem.AddResidualBlock(cost, nullptr, x, o);
  if (offset_channels.size() < static_cast<size_t>(kMaxOffsets)) {
    problem.SetManifold(o, new ceres::SubsetManifold(kMaxOffsets, {kMaxOffsets - 1}));
  }
  ceres::Solver::Summary summary;
  ceres::Solve(StateFitOptions(max_iterations), &problem, &summary);
  SegmentStateFit out;
  out.message = summary.message;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  for (int i = 0; i < kNx; ++i) out.x(i) = x[i];
  out.offsets.assign(o, o + offset_channels.size());
  out.improved = summary.termination_type != ceres::FAILURE &&
                 summary.final_cost <= summary.initial_cost && !summary.iterations.empty() &&
                 out.x.allFinite();
  // Standard errors: s^2 (J^T J)^-1 of (state, offsets) at the solution,
  // s^2 the window's residual variance (its dof: residuals - unknowns).
  const int nu = kNx + static_cast<int>(offset_channels.size());
  const int nr = data.NumMeasurementResiduals();
  std::vector<double> r(static_cast<size_t>(nr));
  std::vector<double> jx(static_cast<size_t>(nr) * kNx), jo(static_cast<size_t>(nr) * kMaxOffsets);
  const double* params[2] = {x, o};
  double* jac[2] = {jx.data(), jo.data()};
  if (nr > nu && cost->Evaluate(params, r.data(), jac)) {
    Eigen::MatrixXd J(nr, nu);
    double ss = 0;
    for (int k = 0; k < nr; ++k) {
      ss += r[k] * r[k];
      for (int i = 0; i < kNx; ++i) J(k, i) = jx[k * kNx + i];
      for (int j = 0; j < nu - kNx; ++j) J(k, kNx + j) = jo[k * kMaxOffsets + j];
    }
    const Eigen::MatrixXd F = J.transpose() * J;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(F);
    if (ldlt.info() == Eigen::Success && ldlt.isPositive() && ldlt.rcond() > 1e-12) {
      const Eigen::MatrixXd C = ldlt.solve(Eigen::MatrixXd::Identity(nu, nu)) * (ss / (nr - nu));
      for (int j = 0; j < nu - kNx; ++j) {
        const double v = C(kNx + j, kNx + j);
        out.offset_std_errors.push_back(v > 0 && std::isfinite(v) ? std::sqrt(v) : NAN);
      }
    }
  }
  if (out.offset_std_errors.size() != offset_channels.size()) {
    out.offset_std_errors.assign(offset_channels.size(), NAN);
  }
  return out;
}

}  // namespace trms
