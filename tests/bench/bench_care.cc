// CARE benchmarks on a TRMS-like problem: the model linearised near the
// equilibrium alpha_v = 0.1, alpha_h = 0.2 rad (6 states, 2 inputs),
// Q = diag(200, 100, 10, 5, 1e-3, 1e-3), R = diag(1e3, 2e3).
//   BM_CareCold         FixedCareSolver<6,2>::Solve (Schur, no heap)
//   BM_CareWarm         FixedCareSolver<6,2>::SolveWarm from the solution at
//                       the previous sample (10 ms earlier on a trajectory)
//   BM_CareDynamicCold  SolveCare (dynamic sizes), for comparison
//   BM_CareDynamicWarm  SolveCareWarm (dynamic sizes, Bartels-Stewart)
// Run: trms_bench --benchmark_filter=Care --benchmark_repetitions=5
//      --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cstdlib>

#include "trms/care.h"
#include "trms/model.h"

namespace {

struct TrmsCare {
  trms::StateMatrix A, A_prev, Q;
  trms::InputMatrix B, B_prev;
  Eigen::Matrix2d R;
  Eigen::Matrix<double, 6, 6> X_prev;
};

const TrmsCare& Problem() {
  static const TrmsCare problem = [] {
    const trms::Parameters p = trms::NominalParameters();
    const trms::Equilibrium eq = trms::ComputeEquilibrium(p, 0.1, 0.2);
    if (!eq.converged) std::abort();
    TrmsCare c;
    // A tracking state: the equilibrium's angles and rotor speeds, pitch and
    // yaw moving at 0.2 and 0.3 rad/s. The previous sample, 10 ms earlier:
    // angles 2 and 3 mrad back, rates 0.02 and 0.03 rad/s lower, main rotor
    // 1 rad/s slower (the same steps as the warm-path test in care_warm_test.cc).
    trms::StateVector x = eq.x, step;
    x(trms::kDAlphaV) = 0.2;
    x(trms::kDAlphaH) = 0.3;
    step << 0.002, 0.003, 0.02, 0.03, 1.0, 0.0;
    const trms::Linearization lin = trms::Linearize(p, x, eq.u);
    const trms::Linearization lin_prev = trms::Linearize(p, x - step, eq.u);
    if (!lin.ok || !lin_prev.ok) std::abort();
    c.A = lin.A;
    c.B = lin.B;
    c.A_prev = lin_prev.A;
    c.B_prev = lin_prev.B;
    c.Q = Eigen::Matrix<double, 6, 1>(200, 100, 10, 5, 1e-3, 1e-3).asDiagonal();
    c.R = Eigen::Vector2d(1e3, 2e3).asDiagonal();
    trms::FixedCareSolver<6, 2> solver;
    const auto& r = solver.Solve(c.A_prev, c.B_prev, c.Q, c.R);
    if (r.status != trms::CareStatus::kSuccess) std::abort();
    c.X_prev = r.X;
    return c;
  }();
  return problem;
}

void BM_CareCold(benchmark::State& state) {
  const TrmsCare& c = Problem();
  trms::FixedCareSolver<6, 2> solver;
  double residual = 0;
  for (auto _ : state) {
    const auto& r = solver.Solve(c.A, c.B, c.Q, c.R);
    benchmark::DoNotOptimize(r.X.data());
    residual = r.residual;
    if (r.status != trms::CareStatus::kSuccess) state.SkipWithError("CARE failed");
  }
  state.counters["residual"] = residual;
}
BENCHMARK(BM_CareCold);

void BM_CareWarm(benchmark::State& state) {
  const TrmsCare& c = Problem();
  trms::FixedCareSolver<6, 2> solver;
  double residual = 0, iterations = 0;
  for (auto _ : state) {
    const auto& r = solver.SolveWarm(c.A, c.B, c.Q, c.R, c.X_prev);
    benchmark::DoNotOptimize(r.X.data());
    residual = r.residual;
    iterations = r.newton_iterations;
    if (r.status != trms::CareStatus::kSuccess || !r.used_warm_start) {
      state.SkipWithError("warm CARE failed or fell back");
    }
  }
  state.counters["residual"] = residual;
  state.counters["newton_iterations"] = iterations;
}
BENCHMARK(BM_CareWarm);

void BM_CareDynamicCold(benchmark::State& state) {
  const TrmsCare& c = Problem();
  const Eigen::MatrixXd A = c.A, B = c.B, Q = c.Q, R = c.R;
  for (auto _ : state) {
    const trms::CareResult r = trms::SolveCare(A, B, Q, R);
    benchmark::DoNotOptimize(r.X.data());
    if (r.status != trms::CareStatus::kSuccess) state.SkipWithError("CARE failed");
  }
}
BENCHMARK(BM_CareDynamicCold);

void BM_CareDynamicWarm(benchmark::State& state) {
  const TrmsCare& c = Problem();
  const Eigen::MatrixXd A = c.A, B = c.B, Q = c.Q, R = c.R, X0 = c.X_prev;
  for (auto _ : state) {
    const trms::CareResult r = trms::SolveCareWarm(A, B, Q, R, X0);
    benchmark::DoNotOptimize(r.X.data());
    if (r.status != trms::CareStatus::kSuccess || !r.used_warm_start) {
      state.SkipWithError("warm CARE failed or fell back");
    }
  }
}
BENCHMARK(BM_CareDynamicWarm);

}  // namespace
