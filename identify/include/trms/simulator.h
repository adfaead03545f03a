// The TRMS plant simulated by SUNDIALS CVODE (Adams by default, BDF on request;
// Newton iterations with the dense linear solver by default, fixed-point on
// request; the Jacobian df/dx is forward-mode autodiff of TrmsModel, never
// finite differences), or by an explicit embedded Runge-Kutta 5(4) pair
// (Dormand-Prince, the closed loop's default: see SimulatorOptions::Method).
//
// Inputs are zero-order hold: Advance(t1, u, d) integrates from the current
// time to t1 with u constant, restarting the integrator (CVodeReInit) at every
// call, so no step ever crosses an input change. A failure is returned as
// data (status, time, flag, CVODE's message), never a silent wrong trajectory.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "trms/model.h"

namespace trms {

struct SimulatorOptions {
  // Linear multistep family: BDF (orders 1-5, robust for stiff parameter sets)
  // or Adams-Moulton (orders 1-12, more accurate per step on this non-stiff
  // model). Both use Newton iterations with the dense solver and the autodiff
  // Jacobian.
  // kDormandPrince: the explicit Runge-Kutta 5(4) pair of Dormand and Prince
  // (1980) with local extrapolation, first-same-as-last stages and the usual
  // step-size controller on the same rtol/atol norm as CVODE's. A one-step
  // method restarts at an input change at no cost and keeps its step size
  // across it, where CVODE restarts at order 1 with a new initial step at
  // every sample (10 us a sample on the closed loop). Non-stiff models only
  // (no Jacobian): the TRMS at Table I's constants has its fastest mode at about
  // -33 1/s against 10 ms samples. Only `max_steps` and the tolerances apply.
  enum class Method { kBdf, kAdams, kDormandPrince };
  Method method = Method::kAdams;
  // Nonlinear solver of every implicit step: Newton iterations (dense LU of
  // I - gamma J with the autodiff Jacobian; robust also for stiff parameter
  // sets) or fixed-point (functional) iteration, with neither a Jacobian nor a
  // linear solve: cheaper per step when the model is not stiff at the steps
  // taken (the Table I TRMS's fastest mode is about -33 1/s against steps of
  // a few ms), meant for Adams. CVODE shrinks the step when it fails to converge.
  enum class NonlinearSolver { kNewton, kFixedPoint };
  NonlinearSolver nonlinear_solver = NonlinearSolver::kNewton;
  double rtol = 1e-8;    // relative tolerance
  double atol = 1e-10;   // absolute tolerance [rad, rad/s]
  long max_steps = 200000;  // internal steps per Advance() call
  bool IsValid(std::string* why) const;
};

// Disturbance torques d(t) = (d_v, d_h) [N m]; may be empty (zero).
using DisturbanceFn = std::function<DisturbanceVector(double t)>;

enum class SimStatus {
  kSuccess,
  kCvodeFailure,   // CVODE returned an error flag (see flag, message)
  kDiverged,       // the state left the model's domain or became non-finite
};
const char* SimStatusName(SimStatus s);

struct AdvanceOutcome {
  SimStatus status = SimStatus::kSuccess;
  double t = 0;          // time reached (the failure time when not kSuccess)
  int cvode_flag = 0;    // CVODE's return flag (< 0 on failure)
  std::string message;   // CVODE's or the model's message
  bool ok() const { return status == SimStatus::kSuccess; }
};

class Simulator {
 public:
  // Setup allocates (CVODE memory, vectors, dense matrix and solver); Advance
  // does not allocate beyond what CVODE does internally.
  Simulator(const Parameters& params, const SimulatorOptions& options = SimulatorOptions());
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  // Sets time and state (the next Advance re-initialises CVODE from here).
  void Reset(double t0, const StateVector& x0);

  // Integrates to t1 > time() with u held constant on [time(), t1) and the
  // disturbance d(t) (may be empty: zero).
  AdvanceOutcome Advance(double t1, const InputVector& u, const DisturbanceFn& d);

  double time() const { return t_; }
  const StateVector& state() const { return x_; }
  const Parameters& params() const { return params_; }
  long total_steps() const { return total_steps_; }

  struct Impl;        // CVODE callbacks reach the simulator through this
  struct ExplicitRk;  // the Dormand-Prince integrator (simulator.cc)

 private:
  AdvanceOutcome AdvanceExplicit(double t1, const InputVector& u, const DisturbanceFn& d);

  Parameters params_;
  SimulatorOptions options_;
  double t_ = 0;
  StateVector x_ = StateVector::Zero();
  long total_steps_ = 0;
  std::unique_ptr<Impl> impl_;        // CVODE (nullptr for kDormandPrince)
  std::unique_ptr<ExplicitRk> erk_;   // kDormandPrince (nullptr for CVODE)
};

// A whole trajectory on a zero-order-hold input sequence: u[k] (and, when
// given, the disturbance dk[k]) is applied on [t[k], t[k+1]); the result holds
// the state at every t[k] (x[0] = x0). Disturbance functions d(t) are added to
// the piecewise-constant dk.
struct SimulationResult {
  std::vector<double> t;
  std::vector<StateVector> x;  // x[k] at t[k]; shorter than t on failure
  AdvanceOutcome outcome;      // the first failure, or success
};
SimulationResult Simulate(const Parameters& params, const StateVector& x0,
                          const std::vector<double>& t, const std::vector<InputVector>& u,
                          const std::vector<DisturbanceVector>& dk, const DisturbanceFn& d,
                          const SimulatorOptions& options = SimulatorOptions());

// Classical fixed-step RK4 of the same model on the same ZOH input sequence,
// with `substeps` steps per sample. Used by the identification (its residuals
// are templated on it) and as an independent reference in tests.
template <typename T>
bool Rk4Step(const TrmsModel& model, const ParameterSet<T>& p, const T* u, const T* d, double h,
             T* x) {
  T k1[kNx], k2[kNx], k3[kNx], k4[kNx], xt[kNx];
  if (!model(x, u, d, p, k1)) return false;
  for (int i = 0; i < kNx; ++i) xt[i] = x[i] + T(0.5 * h) * k1[i];
  if (!model(xt, u, d, p, k2)) return false;
  for (int i = 0; i < kNx; ++i) xt[i] = x[i] + T(0.5 * h) * k2[i];
  if (!model(xt, u, d, p, k3)) return false;
  for (int i = 0; i < kNx; ++i) xt[i] = x[i] + T(h) * k3[i];
  if (!model(xt, u, d, p, k4)) return false;
  for (int i = 0; i < kNx; ++i) x[i] += T(h / 6.0) * (k1[i] + T(2) * k2[i] + T(2) * k3[i] + k4[i]);
  return true;
}

}  // namespace trms
