// Rotor speeds logged in arbitrary units (issue 12, item 3;
// `--fit-speed-scale omega_m,omega_t`).
//
// A rig logs its rotor speeds as tacho volts or krpm. With `fit_speed_scale`
// on a channel c (omega_m and/or omega_t) the fit has one more unknown per
// listed channel, the scale S_c shared by every log (the same tacho):
//     model rotor speed [rad/s] = S_c x logged value.
// The model, its constants and the fitted parameter file stay in rad/s.
//
// Why the constants cannot absorb the scale (docs/model.md): the main
// rotor's kinetic energy a7/2 (omega_m + cos(alpha_v) dalpha_h)^2 adds the
// rotor speed to the yaw rate, and a6 couples the tail rotor with the pitch
// rate, both in rad/s. Those coupling terms are the only thing that pins the
// scale: the thrust and drag constants absorb it elsewhere. Exactly: with
// omega = S w, the constants a7 / S, kfv / S^2, ktv / S^2, ktm / S^2,
// Bmr / S and kum reproduce every term of the model in w but one, the main
// rotor's reaction to the yaw, a7 d/dt(cos(alpha_v) dalpha_h) in the rotor
// equation (the yaw row's a7 cos^2 share is lumped into a4); for the tail,
// a6 / S, kfh / S^2, ktt / S^2, kth / S^2, Btr / S and kut leave only
// a6 ddalpha_v in the tail rotor's equation.
// A weakly pinned scale is flagged by the identifiability analysis (not
// determined: no standard error) like any other unknown.
//
// Formulation in the fit (FitParameters, fit.h):
//  * Start S0_c (FitOptions::speed_scale_start; 1 when 0). The fit works on
//    copies of the logs whose scaled columns are multiplied by S0_c (so the
//    noise estimates, the state guesses and the continuity weights are in
//    rad/s at the start scale; a given noise level or quantisation step of
//    that channel, in logged units, is multiplied as well), and fits
//    S_c = S0_c exp(theta_c): one Ceres block for all listed channels,
//    shared by every log, in log coordinates (a factor off is a straight line).
//  * With y' = S0 y (the scaled log) and sigma' its noise level, the
//    measurement residual of a scaled channel is, in the noise units of the
//    log (the noise is on the logged value),
//        r = (x / q - y') / sigma',   q = exp(theta) = S / S0;
//    SpeedScaleSegmentCost wraps the segment cost (evaluated without the
//    robust loss) and applies this, then the loss per sample, as
//    OffsetSegmentCost does for the encoder offsets.
//  * The analysis treats theta_c as a further parameter after the offsets:
//    profiled out of the parameters' information (offsets.h ProfileOffsets),
//    its standard error s sqrt(F^+) is relative (d/dtheta = a relative
//    change of S), so std(S) = S std(theta); not determined when its relative
//    standard error exceeds identifiability_threshold or it lies along a null
//    direction. The parameters' covariance is then the pseudo-inverse of the
//    reduced information (CovarianceInfo::algorithm "REDUCED_INFORMATION").
//  * Residual statistics and per-sample residuals of a scaled channel are
//    reported in rad/s at the fitted scale (S y - x_hat).
//
// Start by `--init auto` (SearchSpeedScale): first the rotor equations'
// coupling term, a linear regression of the logs alone that gives 1/S
// (EstimateScaleFromCoupling, rotor_coupling.cc); a channel it does not pin
// by a 1-D search over log-spaced candidate scales with the equation-error
// regression (initial_estimate.h) inside; the criterion is the regression's
// acceleration error relative to the RMS of each measured acceleration
// (dimensionless, so it compares scales). See docs/identify.md for what it
// achieves.
#pragma once

#include <array>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <ceres/cost_function.h>

#include "trms/fit.h"
#include "trms/initial_estimate.h"
#include "trms/log.h"
#include "trms/shooting.h"

namespace trms {

// The channels a speed scale may be fitted on: omega_m, omega_t.
bool SpeedScaleChannelAllowed(int channel);
// "omega_m,omega_t" -> the channels; throws InputError naming
// `fit_speed_scale` and the value for any other name or an empty list.
std::array<bool, kNx> ParseSpeedScaleChannels(const std::string& list);

// A copy of `log` with column c multiplied by scale[c] where scale[c] > 0
// (the other columns as they are).
Log ScaleSpeedColumns(const Log& log, const std::array<double, kNx>& scale);

// A segment cost `inner` (residuals without the robust loss, the layout of
// ShootingSegmentCost: measurement rows sample-major, then continuity rows)
// with one more parameter block, theta (scale_channels.size(): q_c =
// exp(theta_c) for each listed channel, in that order); `data` gives the
// measurements y' (data.log), the noise levels and the loss.
// The segment-state blocks (s_j, and s_{j+1} with continuity) hold x~, the
// state with each scaled rotor speed divided by q (units of the log at the
// start scale): inner sees x = q x~. Why: along the direction the constants
// absorb a scale change (a7 / S, kfv / S^2, ...; see the top of this file),
// the rotor-speed states in rad/s move with S, a curve in (theta, x) that
// the fit crept along (250 iterations from 20 % off); in (theta, log p, x~)
// that direction is a straight line. SpeedScaleBlock::ToModelUnits converts
// the fitted x~ back to rad/s.
class SpeedScaleSegmentCost final : public ceres::CostFunction {
 public:
  SpeedScaleSegmentCost(std::unique_ptr<ceres::CostFunction> inner, const SegmentData& data,
                        const std::vector<int>& scale_channels);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  std::unique_ptr<ceres::CostFunction> inner_;
  SegmentData data_;
  std::vector<int> scale_index_;  // per channel slot c < num_channels: index in theta, or -1
  std::vector<int> scale_channels_;  // state index of theta's entries
  int num_inner_blocks_ = 2;
};

// The fit's input at the start scales: copies of the logs with the listed
// channels multiplied by speed_scale_start (1 where 0), and the options with
// the given noise levels and quantisation steps of those channels scaled
// alike. active() false (nothing copied) when no channel is listed.
struct SpeedScaleInput {
  std::vector<Log> logs;
  std::vector<FitLog> fit_logs;  // pointing into `logs`
  FitOptions options;
  std::array<double, kNx> start{};
  std::vector<int> channels;  // the listed channels, in state order
  bool active() const { return !channels.empty(); }
};
SpeedScaleInput PrepareSpeedScaleInput(const std::vector<FitLog>& logs, const FitOptions& options);

// The warning naming the scales not determined (empty list: empty string).
std::string UndeterminedSpeedScaleWarning(const std::vector<std::string>& channels);
// The fitted parameter file's note of the scales (one line per fitted
// channel, naming `fit_speed_scale`); empty without.
std::vector<std::string> SpeedScaleHeader(const FitResult& fit);
// CovarianceInfo::message of a fit with speed scales.
std::string SpeedScaleCovarianceNote();

// The scale of one rotor-speed channel (omega_m or omega_t) from the logs
// alone: the rotor equation's coupling term integrated over windows of
// window_seconds, a linear least-squares fit (rotor_coupling.cc explains).
// Needs the rotor speed, its input and the coupling rate (the yaw rate and
// pitch for omega_m, the pitch rate for omega_t; a rate not in the log is
// the central difference of its angle). ok false, with why, when the logs
// do not give it; relative_std is the regression's standard error of 1/S
// relative to it (first order: of S).
struct CouplingScale {
  bool ok = false;
  double scale = 0;
  double relative_std = std::numeric_limits<double>::infinity();
  double residual_rms = 0;  // of the windows' speed change [logged units]
  int equations = 0;        // windows
  std::string why;
};
CouplingScale EstimateScaleFromCoupling(const std::vector<FitLog>& logs, int channel,
                                        double window_seconds = 0.2);

// `init` auto with unknown speed scales: the scale start of each channel in
// `channels`: its coupling estimate (EstimateScaleFromCoupling) where that
// has a relative standard error <= kCouplingTrust, else from a search with
// the equation-error regression inside: one factor for all such channels over 10^(k/2), k = -6..6, then each channel
// alone by a golden-section search of log10(scale) within half a decade of
// the best (8 regressions a channel); `estimate` is the regression at the
// chosen scales. criterion = sum over the four rows of (acceleration error
// RMS / measured acceleration RMS)^2, dimensionless.
// A channel's coupling estimate is its start (no search) when its relative
// standard error is at most this (SearchSpeedScale's coupling_trust; 0: always search).
constexpr double kCouplingTrust = 0.2;
struct SpeedScaleSearch {
  std::array<double, kNx> scale{};  // chosen start (0 for channels not searched)
  std::array<CouplingScale, kNx> coupling{};  // EstimateScaleFromCoupling per listed channel
  std::array<bool, kNx> from_coupling{};      // the start is the coupling estimate
  double criterion = 0;
  int candidates = 0;               // regressions run
  InitialEstimate estimate;         // at `scale`
  double seconds = 0;
};
SpeedScaleSearch SearchSpeedScale(const std::vector<FitLog>& logs, const Parameters& base,
                                  const ParameterSpec& spec, const InitialEstimateOptions& options,
                                  const std::array<bool, kNx>& channels,
                                  double coupling_trust = kCouplingTrust);

}  // namespace trms
