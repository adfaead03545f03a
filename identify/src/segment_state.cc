// FitSegmentState (trms/shooting.h): one small dense Ceres solve per call.
#include <array>
#include <cmath>
#include <utility>
#include <vector>

#include <ceres/ceres.h>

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

MultiSegmentStateFit FitSegmentStatesAndOffsets(const std::vector<SegmentData>& segments,
                                                const std::vector<StateVector>& guesses,
                                                const std::vector<int>& offset_channels,
                                                int max_iterations) {
  TRMS_DEMAND(!segments.empty() && guesses.size() == segments.size());
  TRMS_DEMAND(!offset_channels.empty() &&
              offset_channels.size() <= static_cast<size_t>(kMaxOffsets));
  std::array<int, kNx> index;
  index.fill(-1);
  for (size_t j = 0; j < offset_channels.size(); ++j) {
    index[offset_channels[j]] = static_cast<int>(j);
  }
  ceres::Problem problem;
  std::vector<std::array<double, kNx>> x(segments.size());
  double o[kMaxOffsets] = {0, 0};
  int nr = 0;
  for (size_t s = 0; s < segments.size(); ++s) {
    CheckStateOnly(segments[s]);
    for (int i = 0; i < kNx; ++i) x[s][static_cast<size_t>(i)] = guesses[s](i);
    auto* cost =
        new ceres::AutoDiffCostFunction<StateOffsetFunctor, ceres::DYNAMIC, kNx, kMaxOffsets>(
            new StateOffsetFunctor(segments[s], index), segments[s].NumMeasurementResiduals());
    problem.AddResidualBlock(cost, nullptr, x[s].data(), o);
    nr += segments[s].NumMeasurementResiduals();
  }
  if (offset_channels.size() < static_cast<size_t>(kMaxOffsets)) {
    problem.SetManifold(o, new ceres::SubsetManifold(kMaxOffsets, {kMaxOffsets - 1}));
  }
  ceres::Solver::Options so = StateFitOptions(max_iterations);
  // The window states are the Schur complement's eliminated blocks.
  so.linear_solver_type = segments.size() > 1 ? ceres::DENSE_SCHUR : ceres::DENSE_QR;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  MultiSegmentStateFit out;
  out.message = summary.message;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  for (const auto& xs : x) {
    StateVector v;
    for (int i = 0; i < kNx; ++i) v(i) = xs[static_cast<size_t>(i)];
    out.x.push_back(v);
  }
  out.offsets.assign(o, o + offset_channels.size());
  // Standard errors: the offsets' block of s^2 (J^T J)^-1 over every
  // unknown (the window states' uncertainty included), s^2 the residual
  // variance (dof: residuals - unknowns).
  const int nu = kNx * static_cast<int>(segments.size()) + static_cast<int>(offset_channels.size());
  out.offset_std_errors.assign(offset_channels.size(), NAN);
  if (nr > nu) {
    ceres::Covariance::Options co;
    ceres::Covariance covariance(co);
    const std::vector<std::pair<const double*, const double*>> block = {{o, o}};
    double c[kMaxOffsets * kMaxOffsets];
    if (covariance.Compute(block, &problem) &&
        covariance.GetCovarianceBlockInTangentSpace(o, o, c)) {
      const double s2 = 2 * summary.final_cost / (nr - nu);
      for (size_t j = 0; j < offset_channels.size(); ++j) {
        const double v = c[j * offset_channels.size() + j] * s2;
        out.offset_std_errors[j] = v > 0 && std::isfinite(v) ? std::sqrt(v) : NAN;
      }
    }
  }
  return out;
}

}  // namespace trms
