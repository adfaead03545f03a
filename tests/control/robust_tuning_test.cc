#include "trms/robust_tuning.h"

#include <gtest/gtest.h>

#include "../cli/cli_test_util.h"
#include "trms/errors.h"

namespace trms {
namespace robust_tuning_test {
namespace {

using trms::testing::SourcePath;

// The ±15 % family: the harder corner moves every constant the way
// data/scenarios/mismatch15.yaml does, the softer one the other way, the
// further ones are seeded corners; all deterministic.
TEST(RobustTuning, CornerFamily) {
  const Parameters p = NominalParameters();
  const std::vector<Parameters> c = CornerPlants(p, 0.15, 4, 7);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_DOUBLE_EQ(c[0].kfv, 0.85 * p.kfv);
  EXPECT_DOUBLE_EQ(c[0].a1, 1.15 * p.a1);
  EXPECT_DOUBLE_EQ(c[0].b2, 0.85 * p.b2);
  EXPECT_DOUBLE_EQ(c[1].kfv, 1.15 * p.kfv);
  EXPECT_DOUBLE_EQ(c[1].a1, 0.85 * p.a1);
  EXPECT_DOUBLE_EQ(c[0].lm, p.lm);  // geometry is not perturbed
  for (int k = 2; k < 4; ++k) {
    const double f = c[k].kfh / p.kfh;
    EXPECT_TRUE(std::abs(f - 0.85) < 1e-12 || std::abs(f - 1.15) < 1e-12) << f;
  }
  const std::vector<Parameters> again = CornerPlants(p, 0.15, 4, 7);
  EXPECT_EQ(again[3].a2, c[3].a2);
  TuningOptions o;
  o.family = PlantFamily::kCorners;
  o.robust = 3;
  EXPECT_EQ(TuningPlantNames(o), (std::vector<std::string>{"harder15", "softer15", "corner2"}));
  EXPECT_THROW(TuningPlants(o), InputError);  // the corners need the model
  EXPECT_EQ(TuningPlants(o, p).size(), 3u);
}

struct GuardCase {
  ControllerConfig start, fragile, sound;
  std::vector<Scenario> scenarios;
  TuningOptions options;
  std::vector<Parameters> plants;
};

// fig4 on the nominal plant and the two corners. `fragile`, Q's alpha_v-rate
// weight 1.2 decades below the start's, tracks fig4 on the model but diverges
// on the harder plant where the start tracks; `sound` (Q's alpha_v weight 1.2
// decades lower) tracks everywhere.
GuardCase MakeGuardCase() {
  GuardCase g;
  g.start = LoadControllerConfig(SourcePath("data/controllers/default.yaml"));
  g.fragile = g.start;
  g.fragile.Q(2, 2) *= std::pow(10.0, -1.2);
  g.sound = g.start;
  g.sound.Q(0, 0) *= std::pow(10.0, -1.2);
  g.scenarios = {LoadScenario(SourcePath("data/scenarios/fig4.yaml"))};
  g.options.family = PlantFamily::kCorners;
  g.options.robust = 2;
  g.options.include_nominal = true;
  g.plants = TuningPlants(g.options, NominalParameters());
  return g;
}

TEST(RobustTuning, GuardReturnsTheBestCandidateThatDoesNotRegress) {
  const GuardCase g = MakeGuardCase();
  const Parameters m = NominalParameters();
  const std::vector<std::string> names = TuningPlantNames(g.options);
  const auto start = RobustnessOutcomes(m, g.start, g.scenarios, g.plants, names, g.options);
  ASSERT_EQ(start.size(), 3u);
  for (const auto& o : start) EXPECT_TRUE(o.ok) << o.plant << ": " << o.failure;
  const auto fragile = RobustnessOutcomes(m, g.fragile, g.scenarios, g.plants, names, g.options);
  EXPECT_TRUE(fragile[0].ok);  // the model: fine
  const auto reg = Regressions(start, fragile);
  ASSERT_EQ(reg.size(), 1u);
  EXPECT_EQ(reg[0].plant, "harder15");
  EXPECT_EQ(reg[0].scenario, "fig4");
  EXPECT_FALSE(reg[0].failure.empty());

  int chosen = 7;
  RobustnessCheck c =
      GuardAgainstRegressions(m, g.start, {g.fragile, g.sound}, g.scenarios, g.plants, g.options,
                              &chosen);
  EXPECT_TRUE(c.performed);
  EXPECT_EQ(chosen, 1);
  EXPECT_EQ(c.returned, "candidate");
  EXPECT_EQ(c.returned_rank, 1);
  EXPECT_EQ(c.candidates_checked, 2);
  EXPECT_EQ(c.start_failures, 0);
  EXPECT_EQ(c.plants, (std::vector<std::string>{"nominal", "harder15", "softer15"}));
  ASSERT_EQ(c.regressions.size(), 1u);  // the best's, as reported
  EXPECT_EQ(c.regressions[0].plant, "harder15");

  c = GuardAgainstRegressions(m, g.start, {g.fragile}, g.scenarios, g.plants, g.options, &chosen);
  EXPECT_EQ(chosen, -1);
  EXPECT_EQ(c.returned, "start");

  c = GuardAgainstRegressions(m, g.start, {g.sound, g.fragile}, g.scenarios, g.plants, g.options,
                              &chosen);
  EXPECT_EQ(chosen, 0);
  EXPECT_EQ(c.returned, "best");
  EXPECT_EQ(c.candidates_checked, 1);
  EXPECT_TRUE(c.regressions.empty());
}

// Robust by default in the library: the nominal plant among the scored ones,
// a failure on any plant makes the candidate a failure, and a small tune
// runs the guard and returns a controller that fails nowhere the start
// succeeds.
TEST(RobustTuning, RobustTuneScoresFailuresAndRunsTheGuard) {
  GuardCase g = MakeGuardCase();
  const Parameters m = NominalParameters();
  g.options.bounds.Resolve(g.start);
  const double nominal_only = EvaluateTuningObjective(m, g.fragile, g.scenarios, {}, g.options);
  EXPECT_LT(nominal_only, kFailurePenalty);
  const double robust = EvaluateTuningObjective(m, g.fragile, g.scenarios, g.plants, g.options);
  EXPECT_GE(robust, kFailurePenalty);  // the harder plant's divergence dominates the mean
  const double start_robust = EvaluateTuningObjective(m, g.start, g.scenarios, g.plants, g.options);
  EXPECT_LT(start_robust, kFailurePenalty);

  trms::testing::TempDir dir;
  const Scenario shortsc = LoadScenario(dir.Write("s.yaml", trms::testing::kShortScenario));
  TuningOptions o = g.options;
  o.robustness_check = true;
  o.budget = 20;
  o.threads = 2;
  const TuningResult r = Tune(m, g.start, {shortsc}, o);
  ASSERT_TRUE(r.robustness_check.performed);
  EXPECT_EQ(r.robustness_check.plants.size(), 3u);
  EXPECT_LE(r.best_cost, r.start_cost);
  const std::vector<std::string> names = TuningPlantNames(o);
  EXPECT_TRUE(Regressions(RobustnessOutcomes(m, g.start, {shortsc}, g.plants, names, o),
                          RobustnessOutcomes(m, r.best, {shortsc}, g.plants, names, o))
                  .empty());
  o.robustness_check = false;  // the library's default: no guard
  EXPECT_FALSE(Tune(m, g.start, {shortsc}, o).robustness_check.performed);
}

}  // namespace
}  // namespace robust_tuning_test
}  // namespace trms
