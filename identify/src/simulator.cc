#include "trms/simulator.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <limits>
#include <sstream>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "trms/errors.h"
#include "trms/io.h"

namespace trms {

const char* SimStatusName(SimStatus s) {
  switch (s) {
    case SimStatus::kSuccess: return "success";
    case SimStatus::kCvodeFailure: return "cvode_failure";
    case SimStatus::kDiverged: return "diverged";
  }
  return "unknown";
}

bool SimulatorOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(std::isfinite(rtol) && rtol > 0 && rtol < 1)) return fail("rtol must be in (0, 1)");
  if (!(std::isfinite(atol) && atol > 0)) return fail("atol must be > 0");
  if (max_steps < 1) return fail("max_steps must be >= 1");
  return true;
}

// Owns every SUNDIALS handle; each return code goes through Check().
struct Simulator::Impl {
  SUNContext ctx = nullptr;
  void* cvode = nullptr;
  N_Vector y = nullptr;
  SUNMatrix J = nullptr;
  SUNLinearSolver ls = nullptr;
  SUNNonlinearSolver nls = nullptr;  // fixed-point only (Newton is CVODE's default)
  bool initialised = false;
  // Per-Advance data read by the callbacks.
  const Parameters* params = nullptr;
  InputVector u = InputVector::Zero();
  const DisturbanceFn* d = nullptr;
  std::string last_error;
  bool model_failed = false;

  static void Check(int flag, const char* call) {
    // Setup calls only: a failure here is a bug (bad arguments from trms).
    TRMS_DEMAND_MSG(flag >= 0, std::string(call) + " returned " + std::to_string(flag));
  }

  DisturbanceVector DisturbanceAt(double t) const {
    return (d != nullptr && *d) ? (*d)(t) : DisturbanceVector::Zero();
  }

  static int Rhs(realtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<Impl*>(user);
    const Eigen::Map<const StateVector> x(N_VGetArrayPointer(y));
    Eigen::Map<StateVector> xd(N_VGetArrayPointer(ydot));
    const DisturbanceVector dv = self->DisturbanceAt(t);
    StateVector out;
    if (!TrmsModel()(x.data(), self->u.data(), dv.data(), *self->params, out.data())) {
      // Recoverable: CVODE retries with a smaller step; if it keeps failing it
      // stops with CV_REPTD_RHSFUNC_ERR / CV_FIRST_RHSFUNC_ERR.
      self->model_failed = true;
      return 1;
    }
    xd = out;
    return 0;
  }

  static int Jac(realtype t, N_Vector y, N_Vector, SUNMatrix Jm, void* user, N_Vector, N_Vector,
                 N_Vector) {
    auto* self = static_cast<Impl*>(user);
    const Eigen::Map<const StateVector> x(N_VGetArrayPointer(y));
    const Linearization lin = Linearize(*self->params, x, self->u, self->DisturbanceAt(t));
    if (!lin.ok) return 1;
    // SUNDenseMatrix is column-major like Eigen's default.
    Eigen::Map<StateMatrix>(SUNDenseMatrix_Data(Jm)) = lin.A;
    return 0;
  }

  static void ErrHandler(int code, const char* module, const char* function, char* msg,
                         void* user) {
    auto* self = static_cast<Impl*>(user);
    self->last_error = std::string(function) + ": " + msg;
  }

  ~Impl() {
    if (cvode) CVodeFree(&cvode);
    if (ls) SUNLinSolFree(ls);
    if (nls) SUNNonlinSolFree(nls);
    if (J) SUNMatDestroy(J);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }
};


// Dormand-Prince 5(4) (Hairer, Norsett, Wanner, "Solving ODEs I", table
// II.5.2), advancing the 5th-order solution. Hand-written rather than SUNDIALS
// ARKODE's ERKStep (same tableau): the loop integrates 6000 ten-millisecond
// zero-order-hold intervals of a 6-state model per minute of simulated time,
// and ERKStep would reset (and re-estimate its first step) at each of them
// and run every stage through generic N_Vector operations; here the stages
// are fixed-size Eigen vectors on the stack, no allocation, and the step size
// carries across the input changes.
struct Simulator::ExplicitRk {
  const Parameters* params = nullptr;
  double rtol = 0, atol = 0;
  long max_steps = 0;
  double h = 0;  // proposed step for the next interval (0: estimate)

  // f(x) with u held and d(t); false outside the model's domain.
  static bool F(const Parameters& p, double t, const StateVector& x, const InputVector& u,
                const DisturbanceFn& d, StateVector* xd) {
    const DisturbanceVector dv = d ? d(t) : DisturbanceVector::Zero();
    return TrmsModel()(x.data(), u.data(), dv.data(), p, xd->data());
  }

  double ErrorNorm(const StateVector& e, const StateVector& x0, const StateVector& x1) const {
    const StateVector scale =
        (atol + rtol * x0.cwiseAbs().cwiseMax(x1.cwiseAbs()).array()).matrix();
    return std::sqrt((e.cwiseQuotient(scale)).squaredNorm() / kNx);
  }

  // Integrates x from t0 to t1 with u held. Returns the outcome; *steps gets
  // the accepted steps.
  AdvanceOutcome Run(double t0, double t1, const InputVector& u, const DisturbanceFn& d,
                     StateVector* x, long* steps) {
    constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
    constexpr double a21 = 1.0 / 5;
    constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
    constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
    constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                     a54 = -212.0 / 729;
    constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247,
                     a64 = 49.0 / 176, a65 = -5103.0 / 18656;
    constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784,
                     b6 = 11.0 / 84;
    // e = b - b^ (the embedded 4th-order weights), for the error estimate.
    constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920,
                     e5 = -17253.0 / 339200, e6 = 22.0 / 525, e7 = -1.0 / 40;
    constexpr double kSafety = 0.9, kMinFactor = 0.2, kMaxFactor = 5.0;

    AdvanceOutcome out;
    out.t = t0;
    const Parameters& p = *params;
    StateVector k1, k2, k3, k4, k5, k6, k7, xt, x_new;
    double t = t0;
    *steps = 0;
    if (!F(p, t, *x, u, d, &k1)) {
      out.status = SimStatus::kDiverged;
      out.message = "the state left the model's domain at t = " + std::to_string(t);
      return out;
    }
    if (!(h > 0)) {
      // First step (Hairer's estimate, simplified): ~1 % of the state's
      // scale over its rate, at most the interval.
      const StateVector sc = (atol + rtol * x->cwiseAbs().array()).matrix();
      const double d0 = std::sqrt(x->cwiseQuotient(sc).squaredNorm() / kNx);
      const double d1 = std::sqrt(k1.cwiseQuotient(sc).squaredNorm() / kNx);
      h = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    }
    const double h_min = 16 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t1));
    long tries = 0;
    while (t < t1) {
      if (++tries > max_steps) {
        out.status = SimStatus::kCvodeFailure;
        out.t = t;
        out.message = "Dormand-Prince: more than " + std::to_string(max_steps) +
                      " steps on one interval at t = " + std::to_string(t);
        return out;
      }
      // The last step lands exactly on t1; the proposed h is kept for the
      // next interval.
      const bool last = t + h >= t1 * (1 - 4 * std::numeric_limits<double>::epsilon());
      const double hs = last ? t1 - t : h;
      bool ok = true;
      xt = *x + hs * a21 * k1;
      ok = ok && F(p, t + c2 * hs, xt, u, d, &k2);
      xt = *x + hs * (a31 * k1 + a32 * k2);
      ok = ok && F(p, t + c3 * hs, xt, u, d, &k3);
      xt = *x + hs * (a41 * k1 + a42 * k2 + a43 * k3);
      ok = ok && F(p, t + c4 * hs, xt, u, d, &k4);
      xt = *x + hs * (a51 * k1 + a52 * k2 + a53 * k3 + a54 * k4);
      ok = ok && F(p, t + c5 * hs, xt, u, d, &k5);
      xt = *x + hs * (a61 * k1 + a62 * k2 + a63 * k3 + a64 * k4 + a65 * k5);
      ok = ok && F(p, t + hs, xt, u, d, &k6);
      if (ok) {
        x_new = *x + hs * (b1 * k1 + b3 * k3 + b4 * k4 + b5 * k5 + b6 * k6);
        ok = F(p, t + hs, x_new, u, d, &k7);
      }
      if (!ok) {
        // A stage left the model's domain: retry with a quarter of the step
        // (as CVODE does on a recoverable right-hand-side failure).
        h = 0.25 * hs;
        if (h < h_min) {
          out.status = SimStatus::kDiverged;
          out.t = t;
          out.message = "the state left the model's domain at t = " + std::to_string(t);
          return out;
        }
        continue;
      }
      const StateVector err =
          hs * (e1 * k1 + e3 * k3 + e4 * k4 + e5 * k5 + e6 * k6 + e7 * k7);
      const double en = ErrorNorm(err, *x, x_new);
      const double factor =
          en > 0 ? std::clamp(kSafety * std::pow(en, -0.2), kMinFactor, kMaxFactor) : kMaxFactor;
      if (!(en <= 1.0)) {
        h = hs * std::min(1.0, factor);
        if (!std::isfinite(en) || h < h_min) {
          out.status = SimStatus::kDiverged;
          out.t = t;
          out.message = "Dormand-Prince: step size underflow at t = " + std::to_string(t);
          return out;
        }
        continue;
      }
      *x = x_new;
      k1 = k7;  // first same as last
      t = last ? t1 : t + hs;
      ++*steps;
      // After a clipped last step, keep the larger of the proposal and the
      // new estimate so that a short final step does not shrink the next
      // interval's first step.
      h = last ? std::max(h, hs * factor) : hs * factor;
    }
    out.t = t1;
    return out;
  }
};

Simulator::Simulator(const Parameters& params, const SimulatorOptions& options)
    : params_(params), options_(options) {
  std::string why;
  TRMS_DEMAND_MSG(options.IsValid(&why), why);
  if (options.method == SimulatorOptions::Method::kDormandPrince) {
    erk_ = std::make_unique<ExplicitRk>();
    erk_->params = &params_;
    erk_->rtol = options.rtol;
    erk_->atol = options.atol;
    erk_->max_steps = options.max_steps;
    return;
  }
  impl_ = std::make_unique<Impl>();
  Impl& m = *impl_;
  Impl::Check(SUNContext_Create(nullptr, &m.ctx), "SUNContext_Create");
  m.y = N_VNew_Serial(kNx, m.ctx);
  TRMS_DEMAND(m.y != nullptr);
  N_VConst(0.0, m.y);
  m.cvode = CVodeCreate(options.method == SimulatorOptions::Method::kAdams ? CV_ADAMS : CV_BDF, m.ctx);
  TRMS_DEMAND(m.cvode != nullptr);
  Impl::Check(CVodeInit(m.cvode, &Impl::Rhs, 0.0, m.y), "CVodeInit");
  Impl::Check(CVodeSetUserData(m.cvode, &m), "CVodeSetUserData");
  Impl::Check(CVodeSetErrHandlerFn(m.cvode, &Impl::ErrHandler, &m), "CVodeSetErrHandlerFn");
  Impl::Check(CVodeSStolerances(m.cvode, options.rtol, options.atol), "CVodeSStolerances");
  if (options.nonlinear_solver == SimulatorOptions::NonlinearSolver::kFixedPoint) {
    m.nls = SUNNonlinSol_FixedPoint(m.y, 0, m.ctx);
    TRMS_DEMAND(m.nls != nullptr);
    Impl::Check(CVodeSetNonlinearSolver(m.cvode, m.nls), "CVodeSetNonlinearSolver");
  } else {
    m.J = SUNDenseMatrix(kNx, kNx, m.ctx);
    TRMS_DEMAND(m.J != nullptr);
    m.ls = SUNLinSol_Dense(m.y, m.J, m.ctx);
    TRMS_DEMAND(m.ls != nullptr);
    Impl::Check(CVodeSetLinearSolver(m.cvode, m.ls, m.J), "CVodeSetLinearSolver");
    Impl::Check(CVodeSetJacFn(m.cvode, &Impl::Jac), "CVodeSetJacFn");
  }
  Impl::Check(CVodeSetMaxNumSteps(m.cvode, options.max_steps), "CVodeSetMaxNumSteps");
  m.params = &params_;
  m.initialised = true;
}

Simulator::~Simulator() = default;

void Simulator::Reset(double t0, const StateVector& x0) {
  t_ = t0;
  x_ = x0;
  if (erk_) erk_->h = 0;  // a new trajectory: estimate the first step again
}

AdvanceOutcome Simulator::AdvanceExplicit(double t1, const InputVector& u, const DisturbanceFn& d) {
  StateVector x = x_;
  long steps = 0;
  AdvanceOutcome out = erk_->Run(t_, t1, u, d, &x, &steps);
  total_steps_ += steps;
  if (!out.ok()) return out;
  if (!x.allFinite()) {
    out.status = SimStatus::kDiverged;
    out.message = "non-finite state at t = " + std::to_string(t1);
    return out;
  }
  x_ = x;
  t_ = t1;
  return out;
}

AdvanceOutcome Simulator::Advance(double t1, const InputVector& u, const DisturbanceFn& d) {
  TRMS_DEMAND(t1 > t_);
  AdvanceOutcome out;
  out.t = t_;
  if (!x_.allFinite() || !u.allFinite()) {
    out.status = SimStatus::kDiverged;
    out.message = "non-finite state or input at t = " + FormatTime(t_) + " s";
    return out;
  }
  if (erk_) return AdvanceExplicit(t1, u, d);
  Impl& m = *impl_;
  m.u = u;
  m.d = &d;
  m.model_failed = false;
  m.last_error.clear();
  Eigen::Map<StateVector>(N_VGetArrayPointer(m.y)) = x_;
  // Restart at the input change: no step crosses it.
  Impl::Check(CVodeReInit(m.cvode, t_, m.y), "CVodeReInit");
  Impl::Check(CVodeSetStopTime(m.cvode, t1), "CVodeSetStopTime");
  realtype treached = t_;
  const int flag = CVode(m.cvode, t1, m.y, &treached, CV_NORMAL);
  long nsteps = 0;
  CVodeGetNumSteps(m.cvode, &nsteps);
  total_steps_ += nsteps;
  const Eigen::Map<const StateVector> y(N_VGetArrayPointer(m.y));
  if (flag < 0) {
    out.status = m.model_failed ? SimStatus::kDiverged : SimStatus::kCvodeFailure;
    out.cvode_flag = flag;
    out.t = treached;
    std::ostringstream ss;
    // CVodeGetReturnFlagName returns a malloc'd string the caller frees.
    char* flag_name = CVodeGetReturnFlagName(flag);
    ss << "CVODE failed at t = " << treached << " s (flag " << flag << ", "
       << (flag_name ? flag_name : "?") << ")";
    std::free(flag_name);
    if (m.model_failed) ss << "; the state left the model's domain";
    if (!m.last_error.empty()) ss << ": " << m.last_error;
    out.message = ss.str();
    return out;
  }
  if (!y.allFinite()) {
    out.status = SimStatus::kDiverged;
    out.t = treached;
    out.message = "non-finite state at t = " + FormatTime(treached) + " s";
    return out;
  }
  x_ = y;
  t_ = t1;
  out.t = t1;
  return out;
}

SimulationResult Simulate(const Parameters& params, const StateVector& x0,
                          const std::vector<double>& t, const std::vector<InputVector>& u,
                          const std::vector<DisturbanceVector>& dk, const DisturbanceFn& d,
                          const SimulatorOptions& options) {
  TRMS_DEMAND(t.size() == u.size());
  TRMS_DEMAND(dk.empty() || dk.size() == t.size());
  SimulationResult res;
  res.t = t;
  res.x.reserve(t.size());
  if (t.empty()) return res;
  Simulator sim(params, options);
  sim.Reset(t[0], x0);
  res.x.push_back(x0);
  for (size_t k = 0; k + 1 < t.size(); ++k) {
    DisturbanceFn dfun;
    if (!dk.empty()) {
      const DisturbanceVector held = dk[k];
      if (d) {
        dfun = [&d, held](double tt) { return DisturbanceVector(held + d(tt)); };
      } else {
        dfun = [held](double) { return held; };
      }
    } else {
      dfun = d;
    }
    const AdvanceOutcome o = sim.Advance(t[k + 1], u[k], dfun);
    if (!o.ok()) {
      res.outcome = o;
      return res;
    }
    res.x.push_back(sim.state());
  }
  res.outcome.t = t.back();
  return res;
}

}  // namespace trms
