#include "trms/simulator.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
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

Simulator::Simulator(const Parameters& params, const SimulatorOptions& options)
    : params_(params), options_(options), impl_(std::make_unique<Impl>()) {
  std::string why;
  TRMS_DEMAND_MSG(options.IsValid(&why), why);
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
}

AdvanceOutcome Simulator::Advance(double t1, const InputVector& u, const DisturbanceFn& d) {
  TRMS_DEMAND(t1 > t_);
  Impl& m = *impl_;
  AdvanceOutcome out;
  out.t = t_;
  if (!x_.allFinite() || !u.allFinite()) {
    out.status = SimStatus::kDiverged;
    out.message = "non-finite state or input at t = " + FormatTime(t_) + " s";
    return out;
  }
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
