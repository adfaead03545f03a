// The closed loop: the CVODE plant (trms::Simulator with its own parameters,
// which may differ from the controller's model), a controller sampled every
// delta with zero-order hold, the scenario's references w(t), disturbance
// torques d(t) on the plant and optional measurement noise on the state the
// controller sees (full state feedback), or the scenario's measurement model
// for a controller with a state estimator (below).
//
// At t_k = k delta, k = 0..N with N = floor(duration / delta) (+1e-9 for
// rounding): the plant state x(t_k) is checked against the divergence bounds,
// the controller gets x_m = x(t_k) + noise, w(t_k) and w(t_{k-1}) (w(0) at
// k = 0), its u is recorded in row k and applied on [t_k, t_{k+1}). The row
// at t_N is recorded (its u is not applied).
//
// A controller with a state estimator (Controller::has_estimator) gets
// instead the measurement y(t_k) of its measured channels: the scenario's
// `measurement` model (noise, then quantisation; its channels must be the
// estimator's `measured`, in order, else InputError), or without one the exact
// channels; its estimate starts from the scenario's x0 for the plant (the
// rig's known start). Every recorded value is finite:
// a failure ends the traces at the last good sample and sets the status.
#pragma once

#include <string>
#include <vector>

#include "trms/controller.h"
#include "trms/scenario.h"
#include "trms/simulator.h"

namespace trms {

struct ClosedLoopOptions {
  // The plant's integrator. Default: the explicit Dormand-Prince 5(4) pair
  // (simulator.h), rtol 1e-7, atol 1e-8 [rad, rad/s], which keeps its step
  // size across the sample boundaries where the input changes;
  // closed_loop_test.cc bounds its distance from HighAccuracySimulatorOptions
  // (CVODE Adams-Newton at rtol 1e-10) on every shipped scenario.
  SimulatorOptions simulator = DefaultSimulatorOptions();
  // Divergence: the run fails when the plant leaves these bounds.
  double max_abs_alpha_v = 1.5707963267948966;  // [rad] pi/2: the beam is vertical
  double max_abs_alpha_h = 3.141592653589793;   // [rad]
  double max_abs_rate = 50.0;                   // |dalpha_v|, |dalpha_h| [rad/s]
  double max_abs_rotor_speed = 1000.0;          // |omega_m|, |omega_t| [rad/s]; U allows ~330
  bool IsValid(std::string* why) const;
  static SimulatorOptions DefaultSimulatorOptions();
  // The reference for accuracy checks (`trms validate --accurate`): CVODE
  // Adams with Newton iterations, rtol 1e-10, atol 1e-12, restarted at every
  // sample.
  static SimulatorOptions HighAccuracySimulatorOptions();
};

enum class ClosedLoopStatus {
  kSuccess,
  kSimulationFailure,  // CVODE failed (message has its time and flag)
  kDiverged,           // the plant left the bounds of ClosedLoopOptions or the model's domain
};
const char* ClosedLoopStatusName(ClosedLoopStatus s);  // "success", "simulation_failure", "diverged"

struct ClosedLoopResult {
  std::string scenario;    // scenario name
  std::string controller;  // controller name
  double delta = 0;        // [s]
  double transient = 0;    // the scenario's [s]
  InputKind input = InputKind::kTorque;  // the plant's: u in N m (tau_m, tau_t) or V (u_m, u_t)
  ClosedLoopStatus status = ClosedLoopStatus::kSuccess;
  double failure_time = 0;  // [s] when not kSuccess
  std::string message;      // the cause when not kSuccess
  // One entry per sample t_k (row k).
  std::vector<double> t;                 // [s]
  std::vector<OutputVector> w;           // reference w(t_k) [rad]
  std::vector<OutputVector> y;           // plant output C x(t_k) [rad]
  std::vector<StateVector> x;            // plant state x(t_k)
  std::vector<StateVector> x_measured;   // what the controller saw (with an estimator: the
                                         // measured channels at their indices, 0 elsewhere)
  std::vector<StateVector> x_hat;        // with an estimator: its x^ used for u(t_k); else empty
  std::vector<InputVector> u;            // applied on [t_k, t_k+1) [N m]
  std::vector<DisturbanceVector> d;      // d(t_k) [N m]
  std::vector<Eigen::Vector2d> R;        // diagonal of the R used for u
  std::vector<uint32_t> events;          // ControllerEvent bits
  std::vector<int> rescales;             // step-6 repetitions
  std::vector<double> step_time_s;       // controller Step() wall time [s]
  EventCounts counts;
  long plant_steps = 0;   // CVODE internal steps
  double wall_time_s = 0;
  bool ok() const { return status == ClosedLoopStatus::kSuccess; }
  size_t size() const { return t.size(); }
};

// Runs `scenario` with `controller` (Reset first) on the plant `plant`.
ClosedLoopResult RunClosedLoop(const Scenario& scenario, const Parameters& plant,
                               Controller& controller,
                               const ClosedLoopOptions& options = ClosedLoopOptions());

// The estimator's RMSE of x^ vs the plant's state per state over the samples
// with t >= t_from (NaN entries when the run has no estimate there).
StateVector EstimationRmse(const ClosedLoopResult& result, double t_from);

// Writes the traces as CSV, atomically, with the header
//   t,w_alpha_v,w_alpha_h,alpha_v,alpha_h,dalpha_v,dalpha_h,omega_m,omega_t,
//   tau_m,tau_t (u_m,u_t for a voltage-input plant),d_v,d_h,R_1,R_2,events
// (the plant's true state; R_i the diagonal of R; events as FormatEvents,
// e.g. "rescale:2|saturated", empty when none).
void WriteTraces(const std::string& path, const ClosedLoopResult& result);

}  // namespace trms
