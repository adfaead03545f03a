#include "trms/offsets.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <ceres/jet.h>
#include <Eigen/QR>

#include "trms/errors.h"
#include "trms/symmetric_eigen.h"

#include "channel_subset.h"

namespace trms {

bool OffsetChannelAllowed(int channel) { return channel == kAlphaV || channel == kAlphaH; }

std::array<bool, kNx> ParseOffsetChannels(const std::string& list) {
  return ParseChannelSubset(list, {"fit_offsets", OffsetChannelAllowed, "an encoder angle",
                                   "(encoder offsets are fitted on alpha_v and alpha_h only)"});
}

OffsetSegmentCost::OffsetSegmentCost(const SegmentData& data,
                                     const std::vector<int>& offset_channels)
    : data_(data) {
  SegmentData plain = data;
  plain.loss = LossType::kNone;
  inner_ = std::make_unique<ShootingSegmentCost>(plain);
  num_inner_blocks_ = data.continuity ? 3 : 2;
  offset_index_ = SubsetSlotIndex(data, offset_channels);
  TRMS_DEMAND(!offset_channels.empty());
  set_num_residuals(inner_->num_residuals());
  *mutable_parameter_block_sizes() = inner_->parameter_block_sizes();
  mutable_parameter_block_sizes()->push_back(static_cast<int>(offset_channels.size()));
}

bool OffsetSegmentCost::Evaluate(double const* const* parameters, double* residuals,
                                 double** jacobians) const {
  if (!inner_->Evaluate(parameters, residuals, jacobians)) return false;
  const double* offsets = parameters[num_inner_blocks_];
  const std::vector<int32_t>& sizes = parameter_block_sizes();
  const int no = sizes.back();
  double* J_off = jacobians ? jacobians[num_inner_blocks_] : nullptr;
  if (J_off) std::fill(J_off, J_off + static_cast<size_t>(num_residuals()) * no, 0.0);
  const int samples = data_.NumMeasurementSamples();
  for (int k = 0; k < samples; ++k) {
    for (int c = 0; c < data_.num_channels; ++c) {
      const int row = k * data_.num_channels + c;
      const int q = offset_index_[c];
      const double inv_sigma = data_.inv_sigma[data_.channels[c]];
      const double r = residuals[row] + (q >= 0 ? offsets[q] * inv_sigma : 0.0);
      // The loss and its derivative d r~ / d r in one pass.
      const ceres::Jet<double, 1> rl =
          RobustResidual(ceres::Jet<double, 1>(r, 0), data_.loss, data_.loss_scale);
      residuals[row] = rl.a;
      if (!jacobians) continue;
      const double g = rl.v[0];
      for (int b = 0; b < num_inner_blocks_; ++b) {
        if (!jacobians[b]) continue;
        double* Jrow = jacobians[b] + static_cast<size_t>(row) * sizes[b];
        for (int i = 0; i < sizes[b]; ++i) Jrow[i] *= g;
      }
      if (J_off && q >= 0) J_off[static_cast<size_t>(row) * no + q] = g * inv_sigma;
    }
  }
  return true;
}

OffsetInformation ProfileOffsets(const Eigen::MatrixXd& F_ext, int num_free, double s,
                                 double rank_tolerance, double max_std_error) {
  const int n = static_cast<int>(F_ext.rows());
  const int no = n - num_free;
  TRMS_DEMAND(no >= 0 && F_ext.cols() == n);
  OffsetInformation out;
  const Eigen::MatrixXd Fpp = F_ext.topLeftCorner(num_free, num_free);
  const Eigen::MatrixXd Fpo = F_ext.topRightCorner(num_free, no);
  const Eigen::MatrixXd Foo = F_ext.bottomRightCorner(no, no);
  // Pseudo-inverse of the (small) offset block: an offset the states absorb
  // entirely has a zero row and column.
  const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(Foo);
  out.parameter_information = Fpp - Fpo * cod.solve(Fpo.transpose());
  out.parameter_information = 0.5 * (out.parameter_information + out.parameter_information.transpose());
  // The offsets' variances: the same rule as the parameters' (fit.cc).
  const SymmetricEigen eig = SymmetricEigenDecomposition(0.5 * (F_ext + F_ext.transpose()));
  const Eigen::VectorXd lambda = eig.values.cwiseMax(0.0);
  const double s_null = rank_tolerance * std::sqrt(lambda.maxCoeff());
  out.std_error.assign(static_cast<size_t>(no), std::numeric_limits<double>::quiet_NaN());
  out.determined.assign(static_cast<size_t>(no), false);
  for (int q = 0; q < no; ++q) {
    double acc = 0;
    bool null = false;
    for (int k = 0; k < n; ++k) {
      const double sv = std::sqrt(lambda(k));
      const double v = eig.vectors(num_free + q, k);
      if (sv > s_null) {
        acc += v * v / lambda(k);
      } else if (std::abs(v) > 1e-6) {
        null = true;
        break;
      }
    }
    const double se = s * std::sqrt(acc);
    if (null || !(se <= max_std_error)) continue;
    out.std_error[q] = se;
    out.determined[q] = true;
  }
  return out;
}

Eigen::MatrixXd PseudoInverseFromSpectrum(const Eigen::VectorXd& singular_values,
                                          const Eigen::MatrixXd& vectors, double s_null) {
  const int n = static_cast<int>(vectors.rows());
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(n, n);
  for (int k = 0; k < singular_values.size(); ++k) {
    const double sv = singular_values(k);
    if (sv > s_null) C.noalias() += vectors.col(k) * vectors.col(k).transpose() / (sv * sv);
  }
  return C;
}

std::string UndeterminedOffsetsWarning(const std::vector<std::string>& names) {
  if (names.empty()) return "";
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  return "encoder offsets not determined by these logs: " + list +
         " (a yaw offset trades against ah0 when ah0 is free: fix ah0, or read only the "
         "differences between logs)";
}

}  // namespace trms
