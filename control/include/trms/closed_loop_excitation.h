// Experiment design for an open-loop-unstable rig: an identification
// excitation played through a stabilising hover-LQR (`trms simulate
// --excitation TYPE --closed-loop CTRL.yaml`).
//
// Design (once): the equilibrium (x_r, u_r) = ComputeEquilibrium(p, alpha_v,
// alpha_h) at the hover reference, A, B = Linearize(p, x_r, u_r) and
// K = R^-1 B' X from the CARE with the controller file's Q and R.
// Every sample k of the dither (t_k, d_k), on the measured state
// y_k = x(t_k) + noise (NoiseScale per channel, as `trms simulate --noise`):
//   u_k = clamp(u_r - K (y_k - x_r) + d_k, u_min, u_max)   (the file's box U)
// held on [t_k, t_k+1) through the CVODE plant (Simulator). u_k is the input
// file to play on the rig; (t_k, u_k, y_k) is the log it should give.
//
// The controller file's delta, Q, R, u_min, u_max are used (either `type`);
// the adaptive keys, the reference settings and an `estimator` are not: the
// LQR acts on the full measured state.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "trms/controller_config.h"
#include "trms/excitation.h"
#include "trms/log.h"
#include "trms/model.h"
#include "trms/simulator.h"

namespace trms {

struct HoverLqrDesign {
  StateVector x_hover = StateVector::Zero();  // x_r [rad, rad/s]
  InputVector u_hover = InputVector::Zero();  // u_r [N m] or [V] (the model's input)
  Eigen::Matrix<double, kNu, kNx> K = Eigen::Matrix<double, kNu, kNx>::Zero();
};

// The LQR at the hover (alpha_v, alpha_h) [rad]. Throws InputError when the
// config is invalid, the model has no equilibrium there (naming `hover` and
// the angles) or the CARE has no stabilising solution.
HoverLqrDesign DesignHoverLqr(const Parameters& p, const ControllerConfig& config, double alpha_v,
                              double alpha_h);

// The dither d_k of an excitation built around the hover input by
// MakeExcitation(u_hover, ...): its u_k - u_hover.
InputSequence DitherOf(const InputSequence& excitation, const InputVector& u_hover);

struct ClosedLoopExcitationOptions {
  double alpha_v = 0;  // hover reference [rad]
  double alpha_h = 0;
  double noise_sigma = 0;  // measurement noise level (NoiseScale), >= 0
  uint64_t noise_seed = 1;
  std::array<bool, kNx> columns{{true, true, true, true, true, true}};  // logged states
  SimulatorOptions simulator;
  // The loop counts as diverged from the first sample where the true pitch
  // or yaw is further than this from the reference [rad], or when the plant
  // integration fails (the result then ends there).
  double divergence_angle = 0.5;
};

struct ClosedLoopExcitationResult {
  HoverLqrDesign design;
  Log inputs;  // t, u actually applied (no state columns): the file to play
  Log log;     // the expected log: t, u and the measured state (`columns`)
  size_t samples = 0;                       // rows of inputs and log
  std::array<size_t, kNu> on_bound{{0, 0}};  // samples each channel was on its bound
  size_t samples_on_bound = 0;              // samples with either channel on a bound
  double saturation_share = 0;              // samples_on_bound / samples
  double max_deviation = 0;  // largest |true angle - reference| over the run [rad]
  bool diverged = false;
  double diverged_at = 0;  // [s], when diverged
  std::string divergence;  // why ("pitch 0.61 rad from the reference", CVODE's message)
};

// Simulates the closed loop over the dither's samples from x0 = x_r (the
// hover). The dither's sample time must be the controller's delta. Throws
// InputError for an invalid config or options (naming `noise_sigma`,
// `divergence_angle`, `dt`), fewer than 2 samples or a non-finite dither;
// a diverging loop is a result (diverged), not an error.
ClosedLoopExcitationResult SimulateClosedLoopExcitation(const Parameters& p,
                                                        const ControllerConfig& config,
                                                        const InputSequence& dither,
                                                        const ClosedLoopExcitationOptions& options);

}  // namespace trms
