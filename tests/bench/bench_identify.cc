// Identification benchmark (issue 3): `trms identify` on the two shipped 60 s
// training logs at 100 Hz (data/logs/train_multisine.csv, train_prbs.csv;
// 2 x 6001 samples, all six channels, noise 0.001), all 24 default-free
// parameters, Table I as the start. Timed: the whole Identify() call (fit,
// identifiability analysis, covariance, free-run validation of both logs), as
// the CLI runs it minus file output. Target: under 5 s wall on 2 cores.
//
// Counters: iterations (Levenberg-Marquardt), fit_pct_min (the worst fit %
// over both logs' outputs alpha_v, alpha_h), solve_s / analysis_s /
// covariance_s (the parts), unidentifiable (count).
// BM_IdentifyAuto2x60s: the same fit started from --init auto (the
// equation-error start, counter init_s, plus the fit); target <= 10 s.
// BM_IdentifyAuto2x60s_stiff: the same without the continuation that
// --init auto runs by default (IdentifyOptions::loose_continuity_auto).
// BM_Identify2x60s_1thread is the same fit on one thread: the baseline of the
// threading gain, measured in the same run. BM_Identify2x60s_sparse_schur:
// the same fit with sparse_schur (the default until session 18; faster, but
// on 2 threads it does not repeat to the bit): the price of the default.
#include <algorithm>
#include <string>

#include <benchmark/benchmark.h>

#include "trms/identify.h"

namespace {

using namespace trms;

std::string Source(const std::string& rel) { return std::string(TRMS_SOURCE_DIR) + "/" + rel; }

void RunIdentify(benchmark::State& state, int threads, InitKind init = InitKind::kParams,
                 bool loose_continuity_auto = true,
                 LinearSolver solver = FitOptions().linear_solver) {
  const std::vector<IdentifyLog> train = {
      {"train_multisine.csv", ReadLog(Source("data/logs/train_multisine.csv"))},
      {"train_prbs.csv", ReadLog(Source("data/logs/train_prbs.csv"))}};
  IdentifyOptions o;
  o.fit.num_threads = threads;
  o.init = init;
  o.loose_continuity_auto = loose_continuity_auto;
  o.fit.linear_solver = solver;
  IdentifyResult r;
  for (auto _ : state) {
    r = Identify(train, {}, NominalParameters(), ParameterSpec::Default(), o);
    benchmark::DoNotOptimize(r);
  }
  if (!r.ok) {
    state.SkipWithError(("identify failed: " + r.message).c_str());
    return;
  }
  double worst = 100;
  for (const LogValidation& v : r.validation) {
    for (const ChannelScore& s : v.scores) {
      if (s.channel == kAlphaV || s.channel == kAlphaH) worst = std::min(worst, s.fit_percent);
    }
  }
  state.counters["iterations"] = r.fit.solver.iterations;
  state.counters["fit_pct_min"] = worst;
  state.counters["solve_s"] = r.fit.solver.seconds;
  state.counters["analysis_s"] = r.fit.solver.analysis_seconds;
  state.counters["covariance_s"] = r.fit.solver.covariance_seconds;
  state.counters["unidentifiable"] = static_cast<double>(r.fit.unidentifiable.size());
  if (init == InitKind::kAuto) state.counters["init_s"] = r.init_estimate.seconds;
}

void BM_Identify2x60s(benchmark::State& state) { RunIdentify(state, 2); }
BENCHMARK(BM_Identify2x60s)->Iterations(1)->Repetitions(3)->Unit(benchmark::kSecond)->UseRealTime();

// The same logs from the start computed by --init auto (init + fit).
void BM_IdentifyAuto2x60s(benchmark::State& state) { RunIdentify(state, 2, InitKind::kAuto); }
BENCHMARK(BM_IdentifyAuto2x60s)
    ->Iterations(1)
    ->Repetitions(3)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

// The same without --init auto's continuation (the fits at the stiff
// continuity throughout, as before session 16): the baseline of its cost.
void BM_IdentifyAuto2x60s_stiff(benchmark::State& state) {
  RunIdentify(state, 2, InitKind::kAuto, false);
}
BENCHMARK(BM_IdentifyAuto2x60s_stiff)
    ->Iterations(1)
    ->Repetitions(3)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

void BM_Identify2x60s_sparse_schur(benchmark::State& state) {
  RunIdentify(state, 2, InitKind::kParams, true, LinearSolver::kSparseSchur);
}
BENCHMARK(BM_Identify2x60s_sparse_schur)
    ->Iterations(1)
    ->Repetitions(3)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

void BM_Identify2x60s_1thread(benchmark::State& state) { RunIdentify(state, 1); }
BENCHMARK(BM_Identify2x60s_1thread)
    ->Iterations(1)
    ->Repetitions(3)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace
