// Control benchmarks: one adaptive RH-LQR sample (docs/model.md steps 2-6) at
// tracking states of the fig4 loop, and the whole 60 s fig4 closed loop, with
// the hover-LQR baseline measured in the same run for comparison.
//
//   build/bin/trms_bench --benchmark_filter='BM_ControllerStep|BM_ClosedLoop'
//   (BM_ControllerStepEkf: the step with the EKF on the encoder angles)
//       --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "trms/closed_loop.h"
#include "trms/controller.h"
#include "trms/controller_config.h"
#include "trms/scenario.h"
#include "trms/simulator.h"
#include "trms/steady_state.h"

namespace {

using namespace trms;

const Scenario& Fig4() {
  static const Scenario s = LoadScenario(std::string(TRMS_SOURCE_DIR) + "/data/scenarios/fig4.yaml");
  return s;
}

const ControllerConfig& DefaultConfig() {
  static const ControllerConfig c =
      LoadControllerConfig(std::string(TRMS_SOURCE_DIR) + "/data/controllers/default.yaml");
  return c;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * static_cast<double>(v.size() - 1))];
}

// One Step() (docs/model.md steps 2-6 for rh_lqr) at the tracking states of the
// fig4 closed loop after its 10 s transient: the plant really runs (so the
// controller's memory x^, u^, R, warm-start X is that of the loop), but only
// the Step() call is timed (manual time); the loop restarts from x0 at 60 s
// and runs the transient again untimed. Counters: the Step's own steady_clock
// timing (median, p99) in us, CARE solutions and Newton iterations per step.
// The shipped controller runs reference_mode: trajectory (its reference
// derivatives are evaluated untimed, as the closed loop does before Step);
// BM_ControllerStepPaper times the paper's static target on the same loop.
// BM_ControllerStepEkf: data/controllers/encoders.yaml (the same controller
// with its EKF) fed the encoder angles of the loop quantised to 2 pi/2048, as
// data/scenarios/encoders.yaml; the timed call is StepMeasured (EKF update,
// Step on x^, EKF prediction).
void StepBenchmark(benchmark::State& state, ControllerType type, bool paper = false,
                   bool ekf = false) {
  ControllerConfig cfg =
      ekf ? LoadControllerConfig(std::string(TRMS_SOURCE_DIR) + "/data/controllers/encoders.yaml")
          : DefaultConfig();
  cfg.type = type;
  if (paper) cfg.reference_mode = ReferenceMode::kPaper;
  const Parameters p = NominalParameters();
  const Scenario& s = Fig4();
  auto ctrl = MakeController(cfg, p);
  Simulator sim(p, ClosedLoopOptions::DefaultSimulatorOptions());
  const DisturbanceFn disturbance = [&s](double t) { return s.Disturbance(t); };
  const double delta = cfg.delta;
  const long first = std::lround(s.transient / delta), last = std::lround(s.duration / delta);
  long k = 0;
  OutputVector w_prev;
  auto sample = [&]() {
    const double t = static_cast<double>(k) * delta;
    const OutputVector w = s.Reference(t);
    const ReferenceSample ref = s.ReferenceTrajectory(t, cfg.reference_filter);
    MeasurementVector y;
    if (ekf) {
      const double q = 2 * M_PI / 2048;
      y = ctrl->estimator().Select(sim.state());
      for (int j = 0; j < y.size(); ++j) y(j) = q * std::round(y(j) / q);
    }
    const auto start = std::chrono::steady_clock::now();
    const InputVector u = ekf ? ctrl->StepMeasured(t, y, w, w_prev, ref)
                              : ctrl->Step(t, sim.state(), w, w_prev, ref);
    const auto stop = std::chrono::steady_clock::now();
    if (!sim.Advance(static_cast<double>(k + 1) * delta, u, disturbance).ok()) {
      state.SkipWithError("the plant failed");
    }
    w_prev = w;
    ++k;
    return std::chrono::duration<double>(stop - start).count();
  };
  auto restart = [&]() {
    ctrl->ResetWithEstimate(s.InitialState(p));
    sim.Reset(0.0, s.InitialState(p));
    w_prev = s.Reference(0.0);
    k = 0;
    while (k < first) sample();
  };
  restart();
  std::vector<double> own;
  own.reserve(1 << 20);
  long solves = 0, iterations = 0, steps = 0, fallbacks = 0, rescaled = 0;
  for (auto _ : state) {
    state.SetIterationTime(sample());
    const StepInfo& info = ctrl->last_step();
    if (own.size() < own.capacity()) own.push_back(info.elapsed_s);
    solves += info.care_solves;
    iterations += info.newton_iterations;
    if (info.events & kEventCareFallback) ++fallbacks;
    if (info.rescales > 0) ++rescaled;
    ++steps;
    if (k == last) restart();
  }
  state.counters["own_median_us"] = 1e6 * Percentile(own, 0.5);
  state.counters["own_p99_us"] = 1e6 * Percentile(own, 0.99);
  state.counters["care_solves_per_step"] = static_cast<double>(solves) / static_cast<double>(steps);
  state.counters["newton_iterations_per_step"] =
      static_cast<double>(iterations) / static_cast<double>(steps);
  state.counters["fallback_share"] = static_cast<double>(fallbacks) / static_cast<double>(steps);
  state.counters["rescaled_share"] = static_cast<double>(rescaled) / static_cast<double>(steps);
}

void BM_ControllerStep(benchmark::State& state) { StepBenchmark(state, ControllerType::kRhLqr); }
BENCHMARK(BM_ControllerStep)->UseManualTime();

// The same controller with its EKF on the quantised encoder angles.
void BM_ControllerStepEkf(benchmark::State& state) {
  StepBenchmark(state, ControllerType::kRhLqr, false, true);
}
BENCHMARK(BM_ControllerStepEkf)->UseManualTime();

// The same loop with docs/model.md's step 4 (reference_mode: paper).
void BM_ControllerStepPaper(benchmark::State& state) {
  StepBenchmark(state, ControllerType::kRhLqr, true);
}
BENCHMARK(BM_ControllerStepPaper)->UseManualTime();

// Baseline: the fixed-gain hover LQR (a 2x6 product and feed-forward).
void BM_ControllerStepLqrHover(benchmark::State& state) {
  StepBenchmark(state, ControllerType::kLqrHover);
}
BENCHMARK(BM_ControllerStepLqrHover)->UseManualTime();

// The whole 60 s fig4 scenario from x0 = 0 (6001 samples). Counters: the
// share of the controller (sum of Step times) and CVODE steps per sample.
// The plant integrator of the loop before the Dormand-Prince default: CVODE
// Adams with fixed-point iterations, rtol = atol = 1e-6, restarted at every
// sample (the *Cvode benchmarks, measured in the same run as the baseline).
ClosedLoopOptions CvodeLoop() {
  ClosedLoopOptions o;
  o.simulator.method = SimulatorOptions::Method::kAdams;
  o.simulator.nonlinear_solver = SimulatorOptions::NonlinearSolver::kFixedPoint;
  o.simulator.rtol = 1e-6;
  o.simulator.atol = 1e-6;
  return o;
}

void ClosedLoopBenchmark(benchmark::State& state, ControllerType type,
                         const ClosedLoopOptions& options = ClosedLoopOptions()) {
  ControllerConfig cfg = DefaultConfig();
  cfg.type = type;
  auto ctrl = MakeController(cfg, NominalParameters());
  double controller_s = 0, wall_s = 0;
  long steps = 0, samples = 0;
  for (auto _ : state) {
    ClosedLoopResult r = RunClosedLoop(Fig4(), NominalParameters(), *ctrl, options);
    if (!r.ok()) state.SkipWithError(r.message.c_str());
    for (double e : r.step_time_s) controller_s += e;
    wall_s += r.wall_time_s;
    steps += r.plant_steps;
    samples += static_cast<long>(r.size());
    benchmark::DoNotOptimize(r);
  }
  state.counters["controller_share"] = controller_s / wall_s;
  state.counters["plant_steps_per_sample"] = static_cast<double>(steps) / static_cast<double>(samples);
}

void BM_ClosedLoopFig4(benchmark::State& state) { ClosedLoopBenchmark(state, ControllerType::kRhLqr); }
BENCHMARK(BM_ClosedLoopFig4)->Unit(benchmark::kMillisecond);

void BM_ClosedLoopFig4LqrHover(benchmark::State& state) {
  ClosedLoopBenchmark(state, ControllerType::kLqrHover);
}
BENCHMARK(BM_ClosedLoopFig4LqrHover)->Unit(benchmark::kMillisecond);

void BM_ClosedLoopFig4Cvode(benchmark::State& state) {
  ClosedLoopBenchmark(state, ControllerType::kRhLqr, CvodeLoop());
}
BENCHMARK(BM_ClosedLoopFig4Cvode)->Unit(benchmark::kMillisecond);

void BM_ClosedLoopFig4LqrHoverCvode(benchmark::State& state) {
  ClosedLoopBenchmark(state, ControllerType::kLqrHover, CvodeLoop());
}
BENCHMARK(BM_ClosedLoopFig4LqrHoverCvode)->Unit(benchmark::kMillisecond);

// Step 3 alone: F = [A B; C 0] factorised at a tracking state of the fig4
// loop's model (its linearisation at the 0.1, 0.2 rad equilibrium, rates
// added), then one solve. BM_SteadyStateStructured is the controller's path
// (the 4x4 block and the exact rcond), BM_SteadyStateGeneral the 8x8 LU and
// its rcond estimate on the same F, the path before.
void SteadyStateBenchmark(benchmark::State& state, SteadyStateMatrix::Path path) {
  const Parameters p = NominalParameters();
  const Equilibrium eq = ComputeEquilibrium(p, 0.1, 0.2);
  StateVector x = eq.x;
  x(kDAlphaV) = 0.1;
  x(kDAlphaH) = -0.05;
  const Linearization lin = Linearize(p, x, eq.u);
  SteadyStateMatrix ss(path);
  SteadyStateMatrix::Vector8 rhs;
  rhs << 0.01, -0.02, 0.3, -0.1, 0.5, 0.2, 0.1, 0.2;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ss.Factorize(lin.A, lin.B));
    SteadyStateMatrix::Vector8 z = ss.Solve(rhs);
    benchmark::DoNotOptimize(z);
  }
  state.counters["rcond"] = ss.rcond();
  state.counters["structured"] = ss.structured();
}
void BM_SteadyStateStructured(benchmark::State& state) {
  SteadyStateBenchmark(state, SteadyStateMatrix::Path::kAuto);
}
BENCHMARK(BM_SteadyStateStructured);
void BM_SteadyStateGeneral(benchmark::State& state) {
  SteadyStateBenchmark(state, SteadyStateMatrix::Path::kGeneral);
}
BENCHMARK(BM_SteadyStateGeneral);

}  // namespace
