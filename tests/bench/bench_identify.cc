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
// BM_Identify2x60s_1thread is the same fit on one thread: the baseline of the
// threading gain, measured in the same run.
#include <algorithm>
#include <string>

#include <benchmark/benchmark.h>

#include "trms/identify.h"

namespace {

using namespace trms;

std::string Source(const std::string& rel) { return std::string(TRMS_SOURCE_DIR) + "/" + rel; }

void RunIdentify(benchmark::State& state, int threads) {
  const std::vector<IdentifyLog> train = {
      {"train_multisine.csv", ReadLog(Source("data/logs/train_multisine.csv"))},
      {"train_prbs.csv", ReadLog(Source("data/logs/train_prbs.csv"))}};
  IdentifyOptions o;
  o.fit.num_threads = threads;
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
}

void BM_Identify2x60s(benchmark::State& state) { RunIdentify(state, 2); }
BENCHMARK(BM_Identify2x60s)->Iterations(1)->Repetitions(3)->Unit(benchmark::kSecond)->UseRealTime();

void BM_Identify2x60s_1thread(benchmark::State& state) { RunIdentify(state, 1); }
BENCHMARK(BM_Identify2x60s_1thread)
    ->Iterations(1)
    ->Repetitions(3)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace
