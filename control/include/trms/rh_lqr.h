// The adaptive receding-horizon LQR of the seed paper (section II.C), as fixed
// in docs/model.md, steps 1-8. Every sample t_k = k delta:
//
//  2. A = df/dx, B = df/du at (x, u^) by autodiff of the one model
//     (trms::Linearize, d = 0: the controller does not know the disturbance);
//     d = f(x, u^) - A x - B u^                 (docs/model.md's fix: x, not x^)
//     c^ = (x - x^)/delta - f(x, u^)            (0 at the first sample)
//     v^ = y^ - C x^
//     r = w(t) + [w(t - delta) - y^]            (w(t - delta) = w(0) at t = 0)
//  3. F = [A B; C 0] (8x8). F is "singular" when the reciprocal condition
//     number of the equilibrated F (steady_state.h) is below rcond_min; then
//     the previous input is held.
//  4. (x_s, u_s) = F^-1 (-d - c^ ; r - v^)
//  5. X = stabilising solution of A'X + XA - X B R^-1 B' X + Q = 0 (docs/model.md's
//     L; FixedCareSolver<6,2>, cold (Schur) at the first sample and after
//     Reset, else Newton-Kleinman warm-started from the previous sample's X, or
//     from 2 X_{k-1} - X_{k-2} when the last two samples used the same R (one
//     Newton iteration less on most samples; the solution is the same unique
//     stabilising X), stopping at a relative change or residual of 1e-9);
//     u = -R^-1 B' X (x - x_s) + u_s
//  6. while u is outside U = [u_min, u_max] (component-wise, closed box):
//     R := gamma R and repeat 5, at most max_rescale times and never past
//     s = R_max (R = s R0, controller_config.h); then, if u is still outside U,
//     clip it onto U (saturation).
//  7. u is applied for delta (the caller's zero-order hold).
//  8. x^ = x, u^ = u, y^ = y, R := mu R with s not below R_min.
//
// Decisions where the paper is silent (also in docs/model.md):
//  * Equilibration in step 3. F mixes units: the input columns of B are
//    ~1/a7 = 1.6e4 and ~1/a6 = 8e4 while the output rows are 1, so the raw
//    rcond is small for a perfectly regular F and would depend on units. The
//    row and column scalings (powers of 2, so exact) make rcond_min a property
//    of F's structure; step 4 solves with the same factorisation.
//  * Holding (steps 3, and when the model is undefined at x or the CARE has no
//    stabilising solution): u = the previous input, R unchanged, but x^ = x,
//    u^ = u (held), y^ = y are updated as in step 8, so the next sample's c^
//    (a one-interval finite difference) and r (the previous error) refer to the
//    interval just elapsed. "Go back to step 2" in the paper cannot mean a
//    stale x^ two samples old divided by one delta.
//  * Start-up with the rotors stopped (the paper's x0 = 0). There d(w|w|)/dw
//    = 0, so A has no thrust derivative and F is exactly singular (docs/model.md
//    step 3: (x, u) = (e_omega_m, (Bmr, 0)) is in its null space). The paper's
//    u^ = 0 held forever would never start the rotors. The input held before
//    the first regular sample (the "previous input" of step 3 when there is
//    none) is therefore the start-up input: the hover input of the
//    controller's model (ComputeEquilibrium(p, 0, 0).u, clipped onto U). It
//    spins both rotors towards their hover speeds; as soon as F is regular
//    (after one sample on the Table I model) the algorithm runs as written.
//    Step 1's u^ = 0 is kept: it is the linearisation input of the
//    first sample only (c^ = 0 there). f is affine in u, but A is not
//    independent of u^: M(alpha_v)^-1 multiplies the torques, so the alpha_v
//    column of A (and d) depend on u^; B depends on x only.
//  * r at the first sample: y^ = 0 is not a measurement (step 1), so the
//    correction [w(t - delta) - y^] is 0 there (as c^ is): r = w(0).
//  * R_min and R_max bound the scale factor of R (controller_config.h).
//  * Trajectory-aware target (an extension, controller key `reference_mode:
//    trajectory`; `paper`, the default of ControllerConfig, is step 4 as
//    above, bit for bit). Step 4's target is an equilibrium with zero rates
//    while the reference moves, so the LQR pulls the rates to 0 and the yaw
//    lags on every slope. In trajectory mode Step's `ref` (reference.h: w and
//    its first two derivatives, the jumps prefiltered with time constant
//    reference_filter) enters step 4:
//      rhs_x = (dw/dt, d2w/dt2, 0, 0) - d - c^,   rhs_y = r - v^,
//      r = ref.w(t) + [ref.w(t - delta) - y^]   (r = ref.w(0) at the first sample)
//    i.e. A x_s + B u_s + d + c^ = x_s' along the reference: x_s carries the
//    reference's rates and u_s is the feedforward of its accelerations on
//    the model linearised at x (the rotor speeds quasi-steady). The same F,
//    factorisation and singularity test; steps 5-8 unchanged.
//  * Measurement noise (an extension, off by default). c^ is a one-sample
//    finite difference, so noise of size sigma on x enters c^, and through
//    step 4 u_s, as ~sigma/delta: with 1 mrad on the angles at delta = 0.01 s
//    the measured fig4 RMSE of the adaptive controller grows from 0.012 to
//    0.039 rad (pitch) and the inputs sit on their bounds most of the time,
//    worse than the fixed-gain baseline (data/scenarios/noise.yaml). The
//    optional controller key c_hat_filter = tau > 0 low-passes c^,
//    c_f := c_f + delta/(tau + delta) (c^ - c_f), a disturbance estimate of
//    bandwidth ~1/tau; 0 keeps the paper's c^.
//
// Step() allocates nothing: fixed-size Eigen types, the model's Jet
// linearisation on the stack, the fixed-size CARE solver and factorisations
// as members (rh_lqr_test.cc counts every heap allocation, malloc and
// operator new, over 2 x 20 s of the fig4 loop: tests/control/heap_counter.h).
//
// Known behaviour (measured on fig4/fig5, see the branch report): the loop is
// weakest where a rotor speed crosses zero (the tail rotor when the yaw
// reverses, the main rotor near alpha_v = -0.19 rad where gravity needs no
// thrust): the thrust derivative 2 k |omega| vanishes, u_s leaves U, step 6
// raises R to R_max and u saturates for a few hundred ms.
#pragma once

#include <Eigen/Core>

#include "trms/care.h"
#include "trms/controller.h"
#include "trms/steady_state.h"

namespace trms {

class RhLqr : public Controller {
 public:
  using Matrix8 = SteadyStateMatrix::Matrix8;
  using Vector8 = SteadyStateMatrix::Vector8;

  // Throws InputError when config is invalid or the model has no hover
  // equilibrium (the start-up input).
  RhLqr(const ControllerConfig& config, const Parameters& model);

  ControllerType type() const override { return ControllerType::kRhLqr; }
  void Reset() override;
  using Controller::Step;
  InputVector Step(double t, const StateVector& x, const OutputVector& w_now,
                   const OutputVector& w_prev, const ReferenceSample& ref) override;

  // The quantities of the last Step (for tests and diagnostics). Steps 2-4
  // fields are valid when `regular` (F was not singular), X and K when the
  // CARE succeeded.
  struct Internals {
    StateMatrix A = StateMatrix::Zero();
    InputMatrix B = InputMatrix::Zero();
    StateVector f = StateVector::Zero();  // f(x, u^)
    StateVector d = StateVector::Zero();
    StateVector c_hat = StateVector::Zero();
    OutputVector v_hat = OutputVector::Zero();
    OutputVector r = OutputVector::Zero();
    Matrix8 F = Matrix8::Zero();
    double rcond = 0;  // of the equilibrated F
    bool regular = false;
    StateVector x_s = StateVector::Zero();
    InputVector u_s = InputVector::Zero();
    StateMatrix X = StateMatrix::Zero();
    Eigen::Matrix<double, kNu, kNx> K = Eigen::Matrix<double, kNu, kNx>::Zero();
  };
  const Internals& internals() const { return in_; }

  const InputVector& startup_input() const { return u_startup_; }
  // s of R = s R0 for the next sample.
  double R_scale() const { return s_; }
  // x^, u^, y^ (step 8's memory).
  const StateVector& x_hat() const { return x_hat_; }
  const InputVector& u_hat() const { return u_hat_; }
  const OutputVector& y_hat() const { return y_hat_; }

 private:
  InputVector Hold(const StateVector& x, uint32_t events);
  bool InU(const InputVector& u) const;
  void Finish(const StateVector& x, const InputVector& u);

  Parameters model_;
  InputVector u_startup_ = InputVector::Zero();
  StateMatrix Q_;
  Eigen::Matrix2d R0_;

  // Step 1 / step 8 memory.
  StateVector x_hat_ = StateVector::Zero();
  InputVector u_hat_ = InputVector::Zero();
  OutputVector y_hat_ = OutputVector::Zero();
  bool first_ = true;         // no sample yet: x^, y^ are not measurements
  bool any_regular_ = false;  // a regular sample has produced an input
  InputVector u_prev_ = InputVector::Zero();  // the input applied on the last interval
  double s_ = 1;              // R = s R0
  bool have_X_ = false;       // warm start available (in_.X)
  bool have_X_before_ = false;
  bool have_X_prev_ = false;  // X_prev_ is the X of the sample before in_.X's
  bool have_X_prev2_ = false;  // X_prev2_ is the X of the sample before X_prev_'s
  double s_of_X_ = 0, s_of_X_prev_ = 0, s_of_X_prev2_ = 0;  // the R scales they were solved with
  StateMatrix X_prev_ = StateMatrix::Zero();
  StateMatrix X_prev2_ = StateMatrix::Zero();
  StateMatrix X_last_ = StateMatrix::Zero();
  StateMatrix X0_ = StateMatrix::Zero();
  StateVector c_filtered_ = StateVector::Zero();  // low-passed c^ (config c_hat_filter > 0)
  bool have_c_ = false;
  OutputVector w_ref_prev_ = OutputVector::Zero();  // the last sample's ref.w (trajectory mode)

  // Workspace.
  Internals in_;
  SteadyStateMatrix ss_;
  FixedCareSolver<kNx, kNu> care_;
};

}  // namespace trms
