#include "trms/shooting.h"

#include <algorithm>

#include "trms/errors.h"

namespace trms {

const char* LossTypeName(LossType t) {
  switch (t) {
    case LossType::kNone: return "none";
    case LossType::kHuber: return "huber";
    case LossType::kCauchy: return "cauchy";
  }
  return "?";
}

LossType ParseLossType(const std::string& name) {
  if (name == "none") return LossType::kNone;
  if (name == "huber") return LossType::kHuber;
  if (name == "cauchy") return LossType::kCauchy;
  throw InputError("`loss`: unknown loss '" + name + "' (expected none, huber or cauchy)");
}

ShootingSegmentCost::ShootingSegmentCost(const SegmentData& data)
    : num_measurement_(data.NumMeasurementResiduals()),
      continuity_(data.continuity),
      inv_sigma_continuity_(data.inv_sigma_continuity) {
  TRMS_DEMAND(data.log != nullptr);
  TRMS_DEMAND(data.k_end > data.k_begin && data.k_end < data.log->size());
  TRMS_DEMAND(data.substeps >= 1);
  TRMS_DEMAND(data.NumResiduals() > 0);
  for (int i = 0; i < kNumParameters; ++i) TRMS_DEMAND(data.slot[i] < data.block_size);
  if (data.block_size == kCompactBlock) {
    inner_ = std::make_unique<
        ceres::AutoDiffCostFunction<SegmentFunctor, ceres::DYNAMIC, kNx, kCompactBlock>>(
        new SegmentFunctor(data), data.NumResiduals());
  } else if (data.block_size == kMediumBlock) {
    inner_ = std::make_unique<
        ceres::AutoDiffCostFunction<SegmentFunctor, ceres::DYNAMIC, kNx, kMediumBlock>>(
        new SegmentFunctor(data), data.NumResiduals());
  } else {
    TRMS_DEMAND(data.block_size == kNumParameters);
    inner_ = std::make_unique<
        ceres::AutoDiffCostFunction<SegmentFunctor, ceres::DYNAMIC, kNx, kNumParameters>>(
        new SegmentFunctor(data), data.NumResiduals());
  }
  set_num_residuals(data.NumResiduals());
  mutable_parameter_block_sizes()->push_back(kNx);
  mutable_parameter_block_sizes()->push_back(data.block_size);
  if (continuity_) mutable_parameter_block_sizes()->push_back(kNx);
}

bool ShootingSegmentCost::Evaluate(double const* const* parameters, double* residuals,
                                   double** jacobians) const {
  double* inner_jacobians[2] = {nullptr, nullptr};
  if (jacobians) {
    inner_jacobians[0] = jacobians[0];
    inner_jacobians[1] = jacobians[1];
  }
  if (!inner_->Evaluate(parameters, residuals, jacobians ? inner_jacobians : nullptr)) {
    return false;
  }
  if (!continuity_) return true;
  // r_cont = w (x_end - s_next): the inner functor returned w x_end.
  const double* s_next = parameters[2];
  for (int i = 0; i < kNx; ++i) {
    residuals[num_measurement_ + i] -= inv_sigma_continuity_[i] * s_next[i];
  }
  if (jacobians && jacobians[2]) {
    double* J = jacobians[2];  // row-major, num_residuals x 6
    std::fill(J, J + static_cast<size_t>(num_residuals()) * kNx, 0.0);
    for (int i = 0; i < kNx; ++i) {
      J[static_cast<size_t>(num_measurement_ + i) * kNx + i] = -inv_sigma_continuity_[i];
    }
  }
  return true;
}

}  // namespace trms
