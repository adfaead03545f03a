#include "trms/rh_lqr.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "trms/errors.h"
#include "trms/io.h"

namespace trms {

namespace {
// The CARE options of the loop. Newton-Kleinman converges quadratically, so a
// relative change of X below 1e-9 leaves an error of ~1e-18: the warm path
// stops there instead of at the library's 1e-12 (one iteration, ~5 us, less
// on most samples). Q was validated SPD when the config was loaded.
CareOptions ControlCareOptions() {
  CareOptions o;
  o.newton_tolerance = 1e-9;
  return o;
}
}  // namespace


RhLqr::RhLqr(const ControllerConfig& config, const Parameters& model)
    : Controller(config), model_(model), care_(ControlCareOptions()) {
  std::string why;
  if (!config.IsValid(&why)) throw InputError("controller: " + why);
  const Equilibrium hover = ComputeEquilibrium(model, 0, 0);
  if (!hover.converged) {
    throw InputError("rh_lqr: the model has no hover equilibrium (residual " +
                     FormatDouble(hover.residual) + "); it is the start-up input");
  }
  u_startup_ = hover.u.cwiseMax(config.u_min).cwiseMin(config.u_max);
  Q_ = config.Q;
  R0_ = config.R;
  Reset();
}

void RhLqr::Reset() {
  x_hat_.setZero();
  u_hat_.setZero();
  y_hat_.setZero();
  first_ = true;
  any_regular_ = false;
  u_prev_ = u_startup_;
  s_ = 1.0;
  have_X_ = false;
  have_X_prev_ = false;
  have_X_prev2_ = false;
  have_X_before_ = false;
  s_of_X_ = s_of_X_prev_ = s_of_X_prev2_ = 0;
  c_filtered_.setZero();
  have_c_ = false;
  w_ref_prev_.setZero();
  in_ = Internals();
  last_ = StepInfo();
  counts_ = EventCounts();
}

bool RhLqr::InU(const InputVector& u) const {
  return (u.array() >= config_.u_min.array()).all() && (u.array() <= config_.u_max.array()).all();
}

void RhLqr::Finish(const StateVector& x, const InputVector& u) {
  x_hat_ = x;
  u_hat_ = u;
  y_hat_ = Output(x);
  u_prev_ = u;
  first_ = false;
}

InputVector RhLqr::Hold(const StateVector& x, uint32_t events) {
  const InputVector u = u_prev_;
  have_X_prev_ = false;  // no X this sample: no extrapolation across it
  have_X_prev2_ = false;
  if (!any_regular_) events |= kEventStartup;
  last_.events |= events;
  last_.u_unsaturated = u;
  last_.R_scale = s_;
  last_.R_diag = (s_ * R0_).diagonal();
  Finish(x, u);  // R unchanged: no step 8 shrink on a held sample
  return u;
}

InputVector RhLqr::Step(double t, const StateVector& x, const OutputVector& w_now,
                        const OutputVector& w_prev, const ReferenceSample& ref) {
  const auto clock_start = std::chrono::steady_clock::now();
  last_ = StepInfo();
  InputVector u;
  do {
    // Step 2.
    const Linearization lin = Linearize(model_, x, u_hat_);
    if (!lin.ok || !x.allFinite()) {
      u = Hold(x, kEventModelFailure);
      break;
    }
    in_.A = lin.A;
    in_.B = lin.B;
    in_.f = lin.f;
    in_.d = lin.f - lin.A * x - lin.B * u_hat_;
    if (first_) {
      in_.c_hat.setZero();
    } else {
      in_.c_hat = (x - x_hat_) / config_.delta - lin.f;
      if (config_.c_hat_filter > 0) {
        // Extension (controller_config.h): exponential smoothing, the
        // discrete first-order low-pass with time constant c_hat_filter.
        const double a = config_.delta / (config_.c_hat_filter + config_.delta);
        c_filtered_ = have_c_ ? StateVector(c_filtered_ + a * (in_.c_hat - c_filtered_)) : in_.c_hat;
        have_c_ = true;
        in_.c_hat = c_filtered_;
      }
    }
    in_.v_hat = y_hat_ - Output(x_hat_);
    const bool trajectory = config_.reference_mode == ReferenceMode::kTrajectory;
    if (!trajectory) {
      in_.r = first_ ? w_now : OutputVector(w_now + (w_prev - y_hat_));
    } else {
      // The paper's one-sample correction on the (prefiltered) reference: it
      // halves the RMSE after the transient on fig4 (measured 0.0030 / 0.0020
      // rad without it, 0.0017 / 0.0011 with).
      in_.r = first_ ? ref.w : OutputVector(ref.w + (w_ref_prev_ - y_hat_));
    }
    w_ref_prev_ = ref.w;

    // Step 3 (steady_state.h: equilibrated F, rcond).
    in_.rcond = ss_.Factorize(in_.A, in_.B);
    in_.F = ss_.F();
    in_.regular = in_.rcond >= config_.rcond_min && in_.rcond > 0;
    if (!in_.regular) {
      u = Hold(x, kEventSingularF);
      break;
    }

    // Step 4.
    Vector8 rhs;
    rhs.head<kNx>() = -in_.d - in_.c_hat;
    if (trajectory) {
      // The target moves along the reference: x_s' rates are w_dot (rows 0,
      // 1 of A x_s + B u_s + d + c^ = x_s'), its accelerations w_ddot (rows
      // 2, 3: u_s becomes the feedforward that gives them), the rotor speeds
      // quasi-steady (rows 4, 5).
      rhs.segment<kNy>(0) += ref.w_dot;
      rhs.segment<kNy>(2) += ref.w_ddot;
    }
    rhs.tail<kNy>() = in_.r - in_.v_hat;
    const Vector8 z = ss_.Solve(rhs);
    in_.x_s = z.head<kNx>();
    in_.u_s = z.tail<kNu>();
    if (!z.allFinite()) {
      in_.regular = false;
      u = Hold(x, kEventSingularF);
      break;
    }

    // Step 5.
    double s = s_;
    Eigen::Matrix2d R = s * R0_;
    // Warm start: the previous sample's X, or, when the last two samples were
    // solved with this same R, its linear extrapolation 2 X_k-1 - X_k-2 (the
    // state moves smoothly, so this is O(delta^2) from the solution instead of
    // O(delta) and Newton-Kleinman needs about one iteration less). Either is
    // only a starting point: the solver converges to the same stabilising X
    // or falls back to the Schur method.
    const bool extrapolate = have_X_ && have_X_prev_ && s == s_of_X_ && s == s_of_X_prev_;
    const bool quadratic = extrapolate && have_X_prev2_ && s == s_of_X_prev2_;
    X_last_ = in_.X;
    if (quadratic) {
      X0_ = 3.0 * (in_.X - X_prev_) + X_prev2_;
    } else if (extrapolate) {
      X0_ = 2.0 * in_.X - X_prev_;
    }
    const auto* res = !have_X_     ? &care_.Solve(in_.A, in_.B, Q_, R)
                      : extrapolate ? &care_.SolveWarm(in_.A, in_.B, Q_, R, X0_)
                                    : &care_.SolveWarm(in_.A, in_.B, Q_, R, in_.X);
    ++last_.care_solves;
    last_.newton_iterations += res->newton_iterations;
    if (res->fell_back) last_.events |= kEventCareFallback;
    if (res->status != CareStatus::kSuccess) {
      u = Hold(x, kEventCareFailure);
      break;
    }
    in_.X = res->X;
    in_.K = res->K;
    have_X_before_ = have_X_;
    have_X_ = true;
    u = -in_.K * (x - in_.x_s) + in_.u_s;

    // Step 6.
    while (!InU(u) && last_.rescales < config_.max_rescale && s < config_.R_max) {
      const double s_up = std::min(config_.gamma * s, config_.R_max);
      const Eigen::Matrix2d R_up = s_up * R0_;
      ++last_.rescales;
      last_.events |= kEventRescale;
      res = &care_.SolveWarm(in_.A, in_.B, Q_, R_up, in_.X);
      ++last_.care_solves;
      last_.newton_iterations += res->newton_iterations;
      if (res->fell_back) last_.events |= kEventCareFallback;
      if (res->status != CareStatus::kSuccess) {
        // Keep the last stabilising design (s, R, X, K); the clip below bounds u.
        last_.events |= kEventCareFailure;
        break;
      }
      s = s_up;
      R = R_up;
      in_.X = res->X;
      in_.K = res->K;
      u = -in_.K * (x - in_.x_s) + in_.u_s;
    }
    X_prev2_ = X_prev_;
    have_X_prev2_ = have_X_prev_;
    s_of_X_prev2_ = s_of_X_prev_;
    X_prev_ = X_last_;
    have_X_prev_ = have_X_before_;
    s_of_X_prev_ = s_of_X_;
    s_of_X_ = s;
    last_.u_unsaturated = u;
    if (Saturate(&u)) last_.events |= kEventSaturated;
    last_.R_scale = s;
    last_.R_diag = R.diagonal();

    // Step 8 (step 7 is the caller's zero-order hold).
    any_regular_ = true;
    Finish(x, u);
    s_ = std::max(config_.mu * s, config_.R_min);
  } while (false);
  counts_.Add(last_);
  last_.elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
  (void)t;
  return u;
}

}  // namespace trms
