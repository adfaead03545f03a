// `trms identify --init auto`: a start for every free constant computed from
// the logs themselves, for a rig whose constants nobody knows (Table I is
// another rig; a start may be orders of magnitude off).
//
// Equation error. The model (model.h) is M(q) a = I(x, u, d) - N(q, qdot)
// with a = (ddalpha_v, ddalpha_h, domega_m, domega_t). With the state and its
// derivative estimated from the log (below), the equation error of sample k
//
//   e_k(p) = M(q_k, p) (a_k - f_acc(x_k, u_k, d_k, p))  =  M a_k - (I - N)
//
//
// (f_acc: the model's accelerations, so that M f_acc = I - N; the one model,
// differentiated by autodiff) is linear in every constant of docs/model.md
// but for two products (kg kfv, Cc ah0): a linear least-squares problem in
// almost all of them, solved by Ceres (Levenberg-Marquardt in linear
// coordinates p_i = scale_i theta_i, the bounds of the spec, the physical
// domain) from any start; it needs no good start, only a valid one. The
// residuals are the model in doubles; the Jacobian is autodiff of the model's
// two sides M a - (I - N) (TrmsModel::Sides, in Jets of the free constants
// only) and, for the acceleration form below, one 4 x 4 solve by M (the
// implicit function theorem; identify/src/equation_error.h).
//
// Derivatives. Every measured channel is smoothed by a Gaussian kernel
// (smoothing_sigma), value and slope of one estimator; unmeasured rates are
// the slopes of their angles, the accelerations the slopes of the smoothed
// rates. The inputs are smoothed by the same kernel, so the linear terms of
// the model hold exactly between the smoothed signals. Samples within
// 8 sigma of a log's ends are left out; every 40 ms is used.
//
// Which logs: the rotor speeds omega_m, omega_t must be measured in every
// log (in any unit: a tacho's volts or krpm are a rotor-speed scale that the
// constants absorb but for the small terms a6 ddalpha_v, a7 cos dalpha_h
// of the rotor equations, which are in rad/s); the rates may be missing.
// Angles-only logs are rejected with a message naming the log.
//
// Two passes. The torque form (M (a - f_acc)) is linear: its optimum is
// found from any valid start, but the yaw and main-rotor equations are
// homogeneous in their constants when no torque is known there (a voltage
// model's only torque scale is b2, in the pitch equation), and their common
// scale is pinned only by small coupling terms (a2, a3, a4, a7 in the pitch
// equation): with noisy derivatives it shrinks towards 0. The acceleration
// form (a - f_acc), in log coordinates from the first pass, is invariant
// along that scale and corrects it (slowly: it is a weak direction).
//
// Limits (measured, README "Fitting your rig's logs"): on noise-free
// closed-loop logs the start is within 10 % in the pitch and tail-rotor
// constants and within a factor 5 in the others; with 1 mrad noise on the
// angles (and encoder quantisation) the 0.04 s kernel leaves the rows
// incoherent; a 0.1 s one gives coherent rows whose common scales are still
// off, which Identify's anchor fit (a1 held, then rescaled to the file's b2;
// identify.cc) and its choice of the smoothing (IdentifyOptions::
// init_smoothing_auto) turn into the fit from the truth's optimum
// (docs/identify.md).
//
// A yaw inertia split with a5 below a quarter of the file's share (the logs
// hold the pitch near one angle: only a4 cos^2 + a5 there is determined) is
// replaced by the file's split at the same value
// (yaw_inertia_split_from_params).
//
// A free constant whose first-pass estimate ends on an open bound (an
// inertia or thrust coefficient at ~0) restarts the second pass from the
// file's value; `kept` lists them.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "trms/fit.h"
#include "trms/parameters.h"

namespace trms {

struct InitialEstimateOptions {
  double smoothing_sigma = 0.04;  // Gaussian smoothing [s]; at least 1.5 sample times
  int max_iterations = 100;            // per pass
  int num_threads = 1;
  bool IsValid(std::string* why) const;
};

struct InitialEstimate {
  Parameters start;                 // the computed start (fixed constants: the file's)
  std::vector<int> estimated;       // free constants computed from the logs
  std::vector<int> kept;            // free constants left at the file's value (see above)
  // RMS acceleration error per row (pitch, yaw, main, tail) [rad/s^2], at the
  // computed start and at the parameter file's values.
  std::array<double, 4> equation_rms{};
  std::array<double, 4> start_equation_rms{};
  // RMS of each measured acceleration over the samples [rad/s^2] (the
  // acceleration form's weights are its inverse).
  std::array<double, 4> acceleration_rms{};
  // a4, a5 split as in the parameter file (their sum at the logs' mean
  // pitch kept): the regression's a5 was below a quarter of the file's share.
  bool yaw_inertia_split_from_params = false;
  double smoothing_sigma = 0;       // the smoothing used [s]
  size_t num_samples = 0;           // samples in the regression
  int iterations = 0;               // Levenberg-Marquardt iterations (both passes)
  double seconds = 0;               // wall time [s]
};

// The start of every constant free in `spec`, from `logs`; the others are
// `base`'s. Throws InputError naming the log for a log without omega_m or
// omega_t, a log shorter than two smoothing windows, or a log whose input
// kind is not base's; and when the regression fails.
InitialEstimate EstimateInitialParameters(const std::vector<FitLog>& logs, const Parameters& base,
                                          const ParameterSpec& spec,
                                          const InitialEstimateOptions& options);

}  // namespace trms
