#include "trms/lqr_hover.h"

#include <chrono>

#include "trms/care.h"
#include "trms/errors.h"
#include "trms/io.h"
#include "trms/steady_state.h"

namespace trms {

LqrHover::LqrHover(const ControllerConfig& config, const Parameters& model) : Controller(config) {
  std::string why;
  if (!config.IsValid(&why)) throw InputError("controller: " + why);
  const Equilibrium hover = ComputeEquilibrium(model, 0, 0);
  if (!hover.converged) {
    throw InputError("lqr_hover: the model has no hover equilibrium (residual " +
                     FormatDouble(hover.residual) + ")");
  }
  x_h_ = hover.x;
  u_h_ = hover.u;
  const Linearization lin = Linearize(model, x_h_, u_h_);
  TRMS_DEMAND(lin.ok);
  SteadyStateMatrix ss;
  const double rcond = ss.Factorize(lin.A, lin.B);
  if (!(rcond >= config.rcond_min) || rcond == 0) {
    throw InputError("lqr_hover: [A B; C 0] at hover is singular (rcond " + FormatDouble(rcond) +
                     " < rcond_min " + FormatDouble(config.rcond_min) + ")");
  }
  for (int j = 0; j < kNy; ++j) {
    SteadyStateMatrix::Vector8 rhs = SteadyStateMatrix::Vector8::Zero();
    rhs(kNx + j) = 1.0;
    const SteadyStateMatrix::Vector8 n = ss.Solve(rhs);
    Nx_.col(j) = n.head<kNx>();
    Nu_.col(j) = n.tail<kNu>();
  }
  FixedCareSolver<kNx, kNu> care;
  const auto& res = care.Solve(lin.A, lin.B, config.Q, config.R);
  if (res.status != CareStatus::kSuccess) {
    throw LqrHoverNoCareSolution(std::string("lqr_hover: no LQR at hover: CARE ") +
                                 CareStatusName(res.status) +
                                 (res.message[0] == '\0' ? std::string() : " (" + std::string(res.message) + ")"));
  }
  K_ = res.K;
  Reset();
}

void LqrHover::Reset() {
  last_ = StepInfo();
  counts_ = EventCounts();
}

InputVector LqrHover::Step(double t, const StateVector& x, const OutputVector& w_now,
                           const OutputVector& w_prev, const ReferenceSample& ref) {
  const auto clock_start = std::chrono::steady_clock::now();
  last_ = StepInfo();
  const OutputVector dw = w_now - Output(x_h_);
  const StateVector x_s = x_h_ + Nx_ * dw;
  InputVector u = u_h_ + Nu_ * dw - K_ * (x - x_s);
  last_.u_unsaturated = u;
  if (!u.allFinite()) {
    // A non-finite measurement: hold the hover input rather than pass NaN on.
    u = u_h_;
    last_.events |= kEventModelFailure;
  }
  if (Saturate(&u)) last_.events |= kEventSaturated;
  last_.R_diag = config_.R.diagonal();
  last_.R_scale = 1.0;
  counts_.Add(last_);
  last_.elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
  (void)t;
  (void)w_prev;
  (void)ref;
  return u;
}

}  // namespace trms
