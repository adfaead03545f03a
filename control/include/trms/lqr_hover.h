// The baseline: a fixed-gain LQR designed once at the hover equilibrium with
// steady-state feed-forward (the classical design of the paper's reference
// [5]), with the same input box U as the adaptive controller.
//
// Design (once, at construction), with (x_h, u_h) = ComputeEquilibrium(p, 0, 0)
// and A, B = Linearize(p, x_h, u_h):
//   K = R0^-1 B' X, X the stabilising solution of A'X + XA - X B R0^-1 B' X + Q = 0;
//   [N_x; N_u] = [A B; C 0]^-1 [0; I_2]   (8x2): the steady state of the
//   linearised model for a constant output offset.
// Every sample:
//   x_s = x_h + N_x (w(t) - C x_h),  u_s = u_h + N_u (w(t) - C x_h),
//   u = u_s - K (x - x_s), clipped onto U.
// There is no integral action: a constant disturbance leaves a steady-state
// error (the weakness the adaptive controller's c^ and r address).
// R stays R0 (the adaptive keys mu, gamma, R_min, R_max, max_rescale are
// ignored). w(t - delta) is not used.
#pragma once

#include "trms/controller.h"
#include "trms/errors.h"

namespace trms {

// The CARE at hover has no stabilising solution for these (valid) weights:
// an outcome of the design, which trms validate reports as a failed baseline
// (exit 1), not as bad input.
class LqrHoverNoCareSolution : public InputError {
 public:
  using InputError::InputError;
};

class LqrHover : public Controller {
 public:
  // Throws InputError when the config is invalid, the model has no hover
  // equilibrium, F at hover is singular (rcond below rcond_min) or the CARE
  // at hover has no stabilising solution (LqrHoverNoCareSolution).
  LqrHover(const ControllerConfig& config, const Parameters& model);

  ControllerType type() const override { return ControllerType::kLqrHover; }
  void Reset() override;
  using Controller::Step;
  InputVector Step(double t, const StateVector& x, const OutputVector& w_now,
                   const OutputVector& w_prev, const ReferenceSample& ref) override;

  const Eigen::Matrix<double, kNu, kNx>& gain() const { return K_; }
  const StateVector& hover_state() const { return x_h_; }
  const InputVector& hover_input() const { return u_h_; }
  const Eigen::Matrix<double, kNx, kNy>& Nx() const { return Nx_; }
  const Eigen::Matrix<double, kNu, kNy>& Nu() const { return Nu_; }

 private:
  StateVector x_h_;
  InputVector u_h_;
  Eigen::Matrix<double, kNu, kNx> K_;
  Eigen::Matrix<double, kNx, kNy> Nx_;
  Eigen::Matrix<double, kNu, kNy> Nu_;
};

}  // namespace trms
