#include "trms/closed_loop.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "trms/errors.h"
#include "trms/io.h"

namespace trms {

const char* ClosedLoopStatusName(ClosedLoopStatus s) {
  switch (s) {
    case ClosedLoopStatus::kSuccess: return "success";
    case ClosedLoopStatus::kSimulationFailure: return "simulation_failure";
    case ClosedLoopStatus::kDiverged: return "diverged";
  }
  return "unknown";
}

SimulatorOptions ClosedLoopOptions::DefaultSimulatorOptions() {
  SimulatorOptions o;
  o.method = SimulatorOptions::Method::kDormandPrince;
  o.rtol = 1e-7;
  o.atol = 1e-8;
  return o;
}

SimulatorOptions ClosedLoopOptions::HighAccuracySimulatorOptions() {
  SimulatorOptions o;
  o.method = SimulatorOptions::Method::kAdams;
  o.nonlinear_solver = SimulatorOptions::NonlinearSolver::kNewton;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  return o;
}

bool ClosedLoopOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!simulator.IsValid(why)) return false;
  if (!(max_abs_alpha_v > 0)) return fail("max_abs_alpha_v must be > 0");
  if (!(max_abs_alpha_h > 0)) return fail("max_abs_alpha_h must be > 0");
  if (!(max_abs_rate > 0)) return fail("max_abs_rate must be > 0");
  if (!(max_abs_rotor_speed > 0)) return fail("max_abs_rotor_speed must be > 0");
  return true;
}

namespace {
bool WithinBounds(const StateVector& x, const ClosedLoopOptions& o) {
  return x.allFinite() && std::abs(x(kAlphaV)) <= o.max_abs_alpha_v &&
         std::abs(x(kAlphaH)) <= o.max_abs_alpha_h &&
         std::max(std::abs(x(kDAlphaV)), std::abs(x(kDAlphaH))) <= o.max_abs_rate &&
         std::max(std::abs(x(kOmegaM)), std::abs(x(kOmegaT))) <= o.max_abs_rotor_speed;
}

// The reason x is outside the bounds (only called when it is).
std::string OutOfBounds(const StateVector& x, const ClosedLoopOptions& o) {
  std::ostringstream ss;
  if (!x.allFinite()) {
    ss << "non-finite plant state";
  } else if (std::abs(x(kAlphaV)) > o.max_abs_alpha_v) {
    ss << "|alpha_v| = " << std::abs(x(kAlphaV)) << " rad > " << o.max_abs_alpha_v;
  } else if (std::abs(x(kAlphaH)) > o.max_abs_alpha_h) {
    ss << "|alpha_h| = " << std::abs(x(kAlphaH)) << " rad > " << o.max_abs_alpha_h;
  } else if (std::max(std::abs(x(kDAlphaV)), std::abs(x(kDAlphaH))) > o.max_abs_rate) {
    ss << "pivot rate (" << x(kDAlphaV) << ", " << x(kDAlphaH) << ") rad/s beyond "
       << o.max_abs_rate;
  } else if (std::max(std::abs(x(kOmegaM)), std::abs(x(kOmegaT))) > o.max_abs_rotor_speed) {
    ss << "rotor speed (" << x(kOmegaM) << ", " << x(kOmegaT) << ") rad/s beyond "
       << o.max_abs_rotor_speed;
  }
  return ss.str();
}
// A scenario's measurement must feed the estimator the channels it expects.
void CheckMeasurement(const Scenario& s, const Controller& c) {
  if (!s.measurement.enabled) return;
  const std::vector<int>& want = c.config().estimator.measured;
  if (s.measurement.channels == want) return;
  auto names = [](const std::vector<int>& v) {
    std::string out = "[";
    for (size_t j = 0; j < v.size(); ++j) out += (j ? ", " : "") + std::string(StateName(v[j]));
    return out + "]";
  };
  throw InputError(s.measurement.where + ": measurement.channels = " + names(s.measurement.channels) +
                   ": the controller's estimator.measured is " + names(want) +
                   " (the same channels in the same order)");
}
}  // namespace

ClosedLoopResult RunClosedLoop(const Scenario& scenario, const Parameters& plant,
                               Controller& controller, const ClosedLoopOptions& options) {
  const auto wall_start = std::chrono::steady_clock::now();
  std::string why;
  TRMS_DEMAND_MSG(options.IsValid(&why), why);
  ClosedLoopResult res;
  res.scenario = scenario.name;
  res.controller = controller.name();
  res.delta = controller.delta();
  res.transient = scenario.transient;
  const double delta = controller.delta();
  const long n = static_cast<long>(std::floor(scenario.duration / delta + 1e-9));
  const size_t rows = static_cast<size_t>(n + 1);
  res.t.reserve(rows);
  res.w.reserve(rows);
  res.y.reserve(rows);
  res.x.reserve(rows);
  res.x_measured.reserve(rows);
  res.u.reserve(rows);
  res.d.reserve(rows);
  res.R.reserve(rows);
  res.events.reserve(rows);
  res.rescales.reserve(rows);
  res.step_time_s.reserve(rows);

  const bool estimating = controller.has_estimator();
  if (estimating) {
    res.x_hat.reserve(rows);
    CheckMeasurement(scenario, controller);
  }
  const MeasurementModel& meas = scenario.measurement;
  std::mt19937_64 meas_rng(meas.seed ^ 0xD1B54A32D192ED03ULL);

  res.input = plant.structure.input;
  Simulator sim(plant, options.simulator);
  sim.Reset(0.0, scenario.InitialState(plant));
  if (estimating) {
    controller.ResetWithEstimate(scenario.InitialState(plant));
  } else {
    controller.Reset();
  }
  const DisturbanceFn disturbance = [&scenario](double t) { return scenario.Disturbance(t); };
  std::mt19937_64 rng(scenario.noise.seed ^ 0x9E3779B97F4A7C15ULL);
  std::normal_distribution<double> normal(0.0, 1.0);
  OutputVector w_prev = scenario.Reference(0.0);
  const bool trajectory = controller.type() == ControllerType::kRhLqr &&
                          controller.config().reference_mode == ReferenceMode::kTrajectory;

  for (long k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * delta;
    const StateVector x = sim.state();
    if (!WithinBounds(x, options)) {
      res.status = ClosedLoopStatus::kDiverged;
      res.failure_time = t;
      res.message = "diverged at t = " + FormatTime(t) + " s: " + OutOfBounds(x, options);
      break;
    }
    StateVector xm = x;
    if (scenario.noise.enabled) {
      for (int i = 0; i < kNx; ++i) xm(i) += scenario.noise.sigma(i) * normal(rng);
    }
    const OutputVector w = scenario.Reference(t);
    ReferenceSample ref;
    if (trajectory) {
      ref = scenario.ReferenceTrajectory(t, controller.config().reference_filter);
    } else {
      ref.w = w;
    }
    InputVector u;
    if (estimating) {
      MeasurementVector y = controller.estimator().Select(x);
      if (meas.enabled) {
        for (int j = 0; j < y.size(); ++j) {
          const int i = meas.channels[static_cast<size_t>(j)];
          if (meas.sigma(i) > 0) y(j) += meas.sigma(i) * normal(meas_rng);
          if (meas.step(i) > 0) y(j) = meas.step(i) * std::round(y(j) / meas.step(i));
        }
      }
      xm.setZero();
      for (int j = 0; j < y.size(); ++j) xm(controller.config().estimator.measured[static_cast<size_t>(j)]) = y(j);
      u = controller.StepMeasured(t, y, w, w_prev, ref);
      res.x_hat.push_back(controller.estimator().x_hat_updated());
    } else {
      u = controller.Step(t, xm, w, w_prev, ref);
    }
    TRMS_DEMAND_MSG(u.allFinite(), std::string(controller.name()) + " returned a non-finite input");
    const StepInfo& info = controller.last_step();
    res.t.push_back(t);
    res.w.push_back(w);
    res.y.push_back(Output(x));
    res.x.push_back(x);
    res.x_measured.push_back(xm);
    res.u.push_back(u);
    res.d.push_back(scenario.Disturbance(t));
    res.R.push_back(info.R_diag);
    res.events.push_back(info.events);
    res.rescales.push_back(info.rescales);
    res.step_time_s.push_back(info.elapsed_s);
    if (k == n) break;
    const AdvanceOutcome o = sim.Advance(static_cast<double>(k + 1) * delta, u, disturbance);
    if (!o.ok()) {
      res.status = o.status == SimStatus::kDiverged ? ClosedLoopStatus::kDiverged
                                                    : ClosedLoopStatus::kSimulationFailure;
      res.failure_time = o.t;
      res.message = o.message;
      break;
    }
    w_prev = w;
  }
  res.counts = controller.counts();
  res.plant_steps = sim.total_steps();
  res.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return res;
}

StateVector EstimationRmse(const ClosedLoopResult& r, double t_from) {
  StateVector sum = StateVector::Zero();
  long n = 0;
  for (size_t k = 0; k < r.x_hat.size() && k < r.x.size(); ++k) {
    if (r.t[k] < t_from - 1e-9) continue;
    sum += (r.x_hat[k] - r.x[k]).cwiseAbs2();
    ++n;
  }
  if (n == 0) return StateVector::Constant(std::numeric_limits<double>::quiet_NaN());
  return (sum / static_cast<double>(n)).cwiseSqrt();
}

void WriteTraces(const std::string& path, const ClosedLoopResult& r) {
  std::ostringstream out;
  out << "t,w_alpha_v,w_alpha_h";
  for (int i = 0; i < kNx; ++i) out << "," << StateName(i);
  out << "," << InputName(r.input, 0) << "," << InputName(r.input, 1)
      << ",d_v,d_h,R_1,R_2,events\n";
  for (size_t k = 0; k < r.size(); ++k) {
    out << FormatDouble(r.t[k]) << "," << FormatDouble(r.w[k](0)) << "," << FormatDouble(r.w[k](1));
    for (int i = 0; i < kNx; ++i) out << "," << FormatDouble(r.x[k](i));
    out << "," << FormatDouble(r.u[k](0)) << "," << FormatDouble(r.u[k](1)) << ","
        << FormatDouble(r.d[k](0)) << "," << FormatDouble(r.d[k](1)) << ","
        << FormatDouble(r.R[k](0)) << "," << FormatDouble(r.R[k](1)) << ","
        << FormatEvents(r.events[k], r.rescales[k]) << "\n";
  }
  WriteFileAtomically(path, out.str());
}

}  // namespace trms
