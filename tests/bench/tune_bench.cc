// One tuning generation as `trms tune` evaluates it: 10 candidate controllers
// (a CMA-ES population around the default) each run on fig4 and fig5 (60 s
// closed loops), on 1 and 2 threads. The ratio of the two medians is the
// threaded speed-up of tuning on this machine.
//
//   build/bin/trms_bench --benchmark_filter=BM_TuneGeneration --benchmark_repetitions=3
//       --benchmark_report_aggregates_only=true
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "trms/cmaes.h"
#include "trms/tuning.h"

namespace {

using namespace trms;

void BM_TuneGeneration(benchmark::State& state) {
  const std::string dir = std::string(TRMS_SOURCE_DIR) + "/data/";
  const ControllerConfig start = LoadControllerConfig(dir + "controllers/default.yaml");
  const std::vector<Scenario> scenarios = {LoadScenario(dir + "scenarios/fig4.yaml"),
                                           LoadScenario(dir + "scenarios/fig5.yaml")};
  const Parameters model = NominalParameters();
  TuningOptions o;
  o.bounds.Resolve(start);
  o.threads = static_cast<int>(state.range(0));
  // The first generation of a seeded CMA-ES from the default: the same 10
  // candidates for both thread counts.
  CmaesOptions co;
  co.lower.assign(kNumTuned, 0.0);
  co.upper.assign(kNumTuned, 1.0);
  co.sigma0 = o.sigma0;
  co.seed = 1;
  Cmaes cma(DecisionFromConfig(start, o.bounds), co);
  const std::vector<Eigen::VectorXd> xs = cma.Ask();
  for (auto _ : state) {
    const std::vector<double> costs = EvaluateParallel(
        xs,
        [&](const Eigen::VectorXd& z, size_t) {
          return CandidateCost(model, start, scenarios, {}, o, z);
        },
        o.threads);
    benchmark::DoNotOptimize(costs);
  }
  state.counters["candidates"] = static_cast<double>(xs.size());
}
BENCHMARK(BM_TuneGeneration)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
