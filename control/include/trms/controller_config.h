// Controller files (YAML, data/controllers/default.yaml): the settings of the
// adaptive RH-LQR (docs/model.md steps 1-8) and of the hover-LQR baseline.
//
//   type:        rh_lqr | lqr_hover
//   delta:       0.01            # sample time [s], > 0
//   Q:           [q1, ..., q6]   # state weight: 6 diagonal entries or a 6x6 matrix (SPD)
//   R:           [r1, r2]        # initial input weight: 2 diagonal entries or a 2x2 matrix (SPD)
//   mu:          0.9             # step 8: R := mu R every sample, 0 < mu < 1
//   gamma:       2               # step 6: R := gamma R while u is outside U, gamma > 1
//   R_min:       0.01            # lower bound of the scale factor s (see below), 0 < R_min <= 1
//   R_max:       100             # upper bound of the scale factor s, R_max >= 1
//   max_rescale: 10              # at most this many step-6 repetitions per sample (integer >= 0)
//   u_min:       [-0.03, -0.01]  # input box U = [u_min, u_max] [N m], u_min < u_max
//   u_max:       [0.03, 0.01]
//   rcond_min:   1e-9            # step 3: F is singular when its reciprocal condition number
//                                # (1-norm, after equilibration) is below this, 0 <= rcond_min < 1
//   c_hat_filter: 0.1            # optional, [s], default 0: time constant of a first-order
//                                # low-pass on step 2's c^ (an extension: 0 is docs/model.md's
//                                # algorithm exactly). c^ = (x - x^)/delta - f divides the
//                                # measurement noise by delta; see rh_lqr.h
//   reference_mode: trajectory   # optional, default paper: step 4's target. paper = docs/model.md's
//                                # static equilibrium (zero rates); trajectory = the target follows
//                                # the reference, its rates and the model's feedforward (rh_lqr.h)
//   reference_filter: 0.2        # optional, [s], default 0, in [0, 1000]: time constant of the
//                                # critically damped prefilter on the reference's jumps (steps,
//                                # pulses, square waves, zoh tables; signal.h) whose derivatives
//                                # trajectory mode uses; 0: jumps unfiltered (zero derivatives)
//   tuning:                      # optional: search bounds of `trms tune` (tuning.h,
//     Q_lower: [..6], Q_upper: [..6], R_lower: [..2], R_upper: [..2], mu: [lo, hi], gamma: [lo, hi],
//     R_min: [lo, hi], R_max: [lo, hi], c_hat_filter: [lo, hi], reference_filter: [lo, hi],
//     process_noise: {STATE: [lo, hi], ...}, measurement_noise: {CHANNEL: [lo, hi], ...}
//                                # (the estimator's noise settings; only with an estimator)
//   estimator:                   # optional: the state estimator (estimator.h); absent or
//     type: ekf                  # `type: none`: the controller gets the full state (as before)
//     measured: [alpha_v, alpha_h]   # the measured channels (state names), Step's y in this order
//     process_noise: {alpha_v: 1e-4, alpha_h: 1e-4, dalpha_v: 0.05, dalpha_h: 0.05,
//                     omega_m: 5, omega_t: 5, d_v: 0.01, d_h: 0.005}
//                                # std dev of the process noise per sqrt(s) (Q_d = diag(q^2) delta)
//                                # of every state (all 6 required) and of the disturbance torques
//                                # d_v, d_h [N m/sqrt(s)] (optional, 0: d is not estimated)
//     measurement_noise: {alpha_v: 8.9e-4, alpha_h: 8.9e-4}
//                                # std dev of each measured channel (all required) [rad, rad/s];
//                                # an encoder of N counts/rev quantises with 2 pi/N / sqrt(12)
//     initial_std: {...}         # optional: std dev of the initial estimate per state (and d_v,
//                                # d_h); default 0.01 rad, 0.1 rad/s, 10 rad/s, 0 N m
//     quantization: {counts_per_rev: 2048}   # optional, or {step: {CHANNEL: size}}: the
//                                # measured channels are rounded to this step (counts_per_rev:
//                                # 2 pi/N on the measured angles); their update is then the
//                                # quantised one (estimator.h), measurement_noise an extra noise
//                                # on top of the rounding. Absent: the Gaussian update (as before)
//     disturbance_model: integrated_random_walk   # optional, default random_walk: d_v, d_h
//                                # as random walks (process_noise d_v, d_h), or as integrated
//                                # random walks: d and its rate d' are states, d' a random walk
//                                # of disturbance_rate_noise, d the integral of d' plus
//                                # process_noise d_v, d_h (estimator.h)
//     disturbance_rate_noise: {d_v: 0.003, d_h: 0.002}   # only with integrated_random_walk,
//                                # optional (default 0): std dev of the rate's process noise
//                                # [N m/s/sqrt(s)]; the rate starts at 0, known
//
// R_min and R_max (docs/model.md step 1 [fix]). Steps 6 and 8 only ever multiply R
// by a positive scalar, so at every sample R = s R0 with R0 the file's R and s
// the scale factor (s = 1 at the start). R_min and R_max bound s, not the
// entries or eigenvalues of R: R_min <= s <= R_max, so the shape of R (the
// relative weight of tau_m and tau_t) is what the file says, and R_min = R_max
// = 1 gives a fixed-weight receding-horizon LQR. They are dimensionless; 1
// must lie in [R_min, R_max].
//
// All keys are required for both types (one schema, so a tuned rh_lqr file and
// its lqr_hover baseline differ only in `type`); lqr_hover uses delta, Q, R
// (= R0), u_min and u_max, and rcond_min for its steady-state matrix, and
// ignores mu, gamma, R_min, R_max and max_rescale (they are still validated).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "trms/model.h"

namespace trms {

enum class ControllerType { kRhLqr, kLqrHover };
const char* ControllerTypeName(ControllerType t);  // "rh_lqr", "lqr_hover"

// How rh_lqr's step 4 builds its target (rh_lqr.h).
enum class ReferenceMode {
  kPaper,       // docs/model.md step 4: a static equilibrium (zero rates) at r
  kTrajectory,  // the target follows the reference, its rates and the model's feedforward
};
const char* ReferenceModeName(ReferenceMode m);  // "paper", "trajectory"

// The controller's state estimator (estimator.h). Indices 0..5 are the
// states (StateIndex), 6 and 7 the disturbance torques d_v, d_h.
enum class EstimatorType { kNone, kEkf };
const char* EstimatorTypeName(EstimatorType t);  // "none", "ekf"
constexpr int kNz = kNx + kNd;                  // the EKF's augmented state (x, d)
const char* AugmentedStateName(int i);          // StateName(i), then d_v, d_h
// The disturbance torques' model in the filter (key `disturbance_model`).
enum class DisturbanceModel { kRandomWalk, kIntegratedRandomWalk };
const char* DisturbanceModelName(DisturbanceModel m);  // "random_walk", "integrated_random_walk"
struct EstimatorConfig {
  EstimatorType type = EstimatorType::kNone;
  std::vector<int> measured;  // state indices, in Step's order (1..6 distinct)
  Eigen::Matrix<double, kNz, 1> process_noise = Eigen::Matrix<double, kNz, 1>::Zero();
  StateVector measurement_noise = StateVector::Zero();  // read at the measured indices
  // Optional key `quantization: {counts_per_rev: N}` (the measured angles) or
  // `{step: {CHANNEL: size}}`: the step of each measured channel's rounding
  // (estimator.h: the quantised update). 0 (the default, key absent): the
  // plain Gaussian update with measurement_noise alone.
  StateVector quantization_step = StateVector::Zero();  // read at the measured indices
  Eigen::Matrix<double, kNz, 1> initial_std =
      (Eigen::Matrix<double, kNz, 1>() << 0.01, 0.01, 0.1, 0.1, 10, 10, 0, 0).finished();
  // Optional key `disturbance_model` (default random_walk, the filter of
  // before) and, with integrated_random_walk, `disturbance_rate_noise:
  // {d_v, d_h}` [N m/s/sqrt(s)], the std dev of the rates' process noise.
  DisturbanceModel disturbance_model = DisturbanceModel::kRandomWalk;
  DisturbanceVector disturbance_rate_noise = DisturbanceVector::Zero();
  bool enabled() const { return type != EstimatorType::kNone; }
};

struct ControllerConfig {
  ControllerType type = ControllerType::kRhLqr;
  double delta = 0.01;  // [s]
  Eigen::Matrix<double, kNx, kNx> Q = Eigen::Matrix<double, kNx, kNx>::Identity();
  Eigen::Matrix<double, kNu, kNu> R = Eigen::Matrix<double, kNu, kNu>::Identity();  // R0
  double mu = 0.9;
  double gamma = 2.0;
  double R_min = 1.0;  // bounds of the scale factor s, R = s R0
  double R_max = 1.0;
  int max_rescale = 10;
  InputVector u_min = InputVector(-0.03, -0.01);  // [N m]
  InputVector u_max = InputVector(0.03, 0.01);    // [N m]
  double rcond_min = 1e-9;
  double c_hat_filter = 0.0;  // [s]; 0: docs/model.md's unfiltered c^
  ReferenceMode reference_mode = ReferenceMode::kPaper;
  double reference_filter = 0.0;  // [s] prefilter time constant of the reference's jumps
  EstimatorConfig estimator;      // type none: full state feedback

  // Every domain condition of the file format above; `why` names the first
  // field that fails and its value.
  bool IsValid(std::string* why) const;
};

// The shipped default (the contents of data/controllers/default.yaml).
ControllerConfig DefaultControllerConfig();

// Reads a controller file. Throws trms::InputError naming file:line, the key
// and the value for: unknown or duplicate keys, missing keys (all listed),
// non-numeric or non-finite values, lists of the wrong length, an unknown
// type, and every domain violation (Q or R not symmetric positive definite,
// mu outside (0, 1), gamma <= 1, R_min/R_max not 0 < R_min <= 1 <= R_max,
// max_rescale not a non-negative integer, u_min >= u_max, delta <= 0,
// rcond_min outside [0, 1)).
ControllerConfig LoadControllerConfig(const std::string& path);

// Writes `config` with the same schema, atomically (Q and R as diagonal lists
// when they are diagonal, else as matrices; numbers round-trip exactly).
// `header` lines become comments at the top. TRMS_DEMANDs config.IsValid().
void SaveControllerConfig(const std::string& path, const ControllerConfig& config,
                          const std::vector<std::string>& header = {});

}  // namespace trms
