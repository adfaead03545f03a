// Per-log encoder offsets in the fit (issue 12, item 5; `--fit-offsets`).
//
// A rig's encoders have an arbitrary zero per run: the logged angle is the
// true angle plus a constant per log and channel. With `fit_offsets` on a
// channel c (alpha_v and/or alpha_h), every training log that measures c gets
// one more unknown o_{l,c} [rad] (a Ceres parameter block per log), and its
// measurement residuals become
//     r_{k,c} = rho~((x_c(t_k) + o_{l,c} - y_c(t_k)) / sigma_c)
// (the fit.h sign convention; the y - (x + o) up to the sign).
//
// The offset enters linearly, so OffsetSegmentCost adds it outside the Jet:
// it wraps a ShootingSegmentCost evaluated without the robust loss, adds
// o / sigma to the rows of the offset channels, then applies the per-sample
// loss with its exact derivative (a Jet of one direction) to the rows and
// their Jacobians. The Jet of the model keeps its 30 directions.
//
// Seeding: the offsets start at 0, so the segment states seeded from the
// measurements (GuessStates) are y - 0, consistent with the start.
//
// Identifiability (measured in tests/identify/offsets_test.cc and
// docs/identify.md): the segment states are free, so an offset is determined
// only where the absolute angle enters the dynamics.
//  * alpha_v: gravity b1 sin(alpha_v) (and the pitch-dependent inertia and
//    rotor moments) pin the absolute pitch: an offset is identifiable.
//  * alpha_h: the yaw angle enters only through the cable, Cc (alpha_h - ah0).
//    With ah0 free, o_{l,h} -> o_{l,h} + d for every log and ah0 -> ah0 - d
//    leaves every residual unchanged: an exact null direction. The analysis
//    then reports the yaw offsets (and ah0) as not determined (no standard
//    error); only differences between logs are. Fix ah0 to determine them
//    through the cable (poorly when Cc is small).
//  * Held-out (`--validate`) logs: their offsets are fitted on the whole log
//    in x0-window-long windows with a state each, parameters fixed
//    (EstimateInitialState, fit.h), and their
//    validation uses y - offset; the std errors are conditional on the fitted
//    parameters. Training logs are validated on the offset-corrected data.
//
// The standard errors come from the reduced information matrix (fit.h) with
// the segment states eliminated; the offsets are eliminated in turn (their
// Schur complement) for the parameters' analysis, so the parameters'
// identifiability and covariance account for the offsets being unknown.
// With offsets the parameter covariance is that matrix's pseudo-inverse
// (CovarianceInfo::algorithm "REDUCED_INFORMATION") rather than
// ceres::Covariance on the compressed problem.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <ceres/cost_function.h>
#include <Eigen/Core>

#include "trms/log.h"
#include "trms/shooting.h"

namespace trms {

// "alpha_v,alpha_h" -> the channels; throws InputError naming `fit_offsets`
// and the value for any other name (or an empty list).
std::array<bool, kNx> ParseOffsetChannels(const std::string& list);
// The channels an offset may be fitted on: alpha_v, alpha_h.
bool OffsetChannelAllowed(int channel);

// A ShootingSegmentCost with one more parameter block: the log's offsets
// (offset_channels.size() values, one per listed channel, in that order).
// Parameter blocks: s_j (6), theta, [s_{j+1} (6)], offsets.
class OffsetSegmentCost final : public ceres::CostFunction {
 public:
  // `data.loss` is applied here, per sample, after adding the offsets.
  OffsetSegmentCost(const SegmentData& data, const std::vector<int>& offset_channels);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  std::unique_ptr<ShootingSegmentCost> inner_;  // without the loss
  SegmentData data_;
  std::vector<int> offset_index_;  // per channel slot c < num_channels: index in offsets, or -1
  int num_inner_blocks_ = 2;
};

// Standard errors of the offsets, and the parameters' information with the
// offsets profiled out, from the reduced information matrix F_ext of
// (free parameters u, offsets) (the segment states already eliminated).
struct OffsetInformation {
  Eigen::MatrixXd parameter_information;  // F_pp - F_po F_oo^+ F_op (nf x nf)
  std::vector<double> std_error;          // per offset [rad]; NaN when not determined
  std::vector<bool> determined;
};
// s = the residual standard deviation (sqrt s^2); an offset is not determined
// when it has a component > 1e-6 along a direction of F_ext whose singular
// value is <= rank_tolerance sigma_max, or when its standard error exceeds
// `max_std_error` [rad].
OffsetInformation ProfileOffsets(const Eigen::MatrixXd& F_ext, int num_free, double s,
                                 double rank_tolerance, double max_std_error);

// sum_k v_k v_k^T / sigma_k^2 over the singular values sigma_k > s_null (the
// columns of `vectors`): the pseudo-inverse of the information matrix with
// the null directions dropped; the parameter covariance (unscaled by s^2)
// of a fit with offsets.
Eigen::MatrixXd PseudoInverseFromSpectrum(const Eigen::VectorXd& singular_values,
                                          const Eigen::MatrixXd& vectors, double s_null);

// The warning naming the offsets not determined ("log:channel"); empty when none.
std::string UndeterminedOffsetsWarning(const std::vector<std::string>& names);

}  // namespace trms
