// FitSegmentState (trms/shooting.h): one small dense Ceres solve per call.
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

}  // namespace

SegmentStateFit FitSegmentState(const SegmentData& data, const StateVector& guess,
                                int max_iterations) {
  TRMS_DEMAND(data.log != nullptr);
  TRMS_DEMAND(data.k_end > data.k_begin && data.k_end < data.log->size());
  TRMS_DEMAND(!data.continuity && data.NumResiduals() > 0);
  for (int i = 0; i < kNumParameters; ++i) TRMS_DEMAND(data.slot[i] < 0);
  SegmentStateFit out;
  out.x = guess;
  auto* cost = new ceres::AutoDiffCostFunction<StateOnlyFunctor, ceres::DYNAMIC, kNx>(
      new StateOnlyFunctor(data), data.NumMeasurementResiduals());
  ceres::Problem problem;
  double x[kNx];
  for (int i = 0; i < kNx; ++i) x[i] = guess(i);
  problem.AddResidualBlock(cost, nullptr, x);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = max_iterations;
  so.logging_type = ceres::SILENT;
  so.function_tolerance = 1e-10;
  so.parameter_tolerance = 1e-10;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  out.message = summary.message;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  for (int i = 0; i < kNx; ++i) out.x(i) = x[i];
  out.improved = summary.termination_type != ceres::FAILURE &&
                 summary.final_cost <= summary.initial_cost && !summary.iterations.empty() &&
                 out.x.allFinite();
  return out;
}

}  // namespace trms
