#include "trms/tuning.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../cli/cli_test_util.h"
#include "trms/errors.h"
#include "trms/plant_sampler.h"

namespace trms {
namespace tuning_test {
namespace {

using ::testing::HasSubstr;
using trms::testing::SourcePath;

TEST(Tuning, DecisionRoundTrip) {
  const ControllerConfig start = LoadControllerConfig(SourcePath("data/controllers/default.yaml"));
  TuningBounds b;
  b.Resolve(start);
  const Eigen::VectorXd z = DecisionFromConfig(start, b);
  for (int i = 0; i < kNumTuned; ++i) {
    EXPECT_GE(z(i), 0.0);
    EXPECT_LE(z(i), 1.0);
  }
  const ControllerConfig back = ConfigFromDecision(start, b, z);
  EXPECT_LT((back.Q - start.Q).norm(), 1e-9 * start.Q.norm());
  EXPECT_LT((back.R - start.R).norm(), 1e-9 * start.R.norm());
  EXPECT_NEAR(back.mu, start.mu, 1e-12);
  EXPECT_NEAR(back.gamma, start.gamma, 1e-12);
  EXPECT_NEAR(back.R_min, start.R_min, 1e-12);
  EXPECT_NEAR(back.R_max, start.R_max, 1e-12);
  EXPECT_NEAR(back.c_hat_filter, start.c_hat_filter, 1e-12);
  EXPECT_NEAR(back.reference_filter, start.reference_filter, 1e-12);
  EXPECT_EQ(back.reference_mode, start.reference_mode);
  // The defaults contain the shipped start and keep every corner valid.
  EXPECT_EQ(b.log10_r_min_lower, -1.0);
  EXPECT_EQ(b.log10_r_min_upper, 0.0);
  EXPECT_EQ(b.log10_r_max_upper, 2.0);
  EXPECT_EQ(b.reference_filter_upper, 0.5);
  for (double corner : {0.0, 1.0}) {
    const ControllerConfig c =
        ConfigFromDecision(start, b, Eigen::VectorXd::Constant(kNumTuned, corner));
    std::string why;
    EXPECT_TRUE(c.IsValid(&why)) << why;
  }
}

// The `tuning:` section's bounds of R_min, R_max and the two filters.
TEST(Tuning, BoundsOfTheScaleAndFiltersFromTheControllerFile) {
  trms::testing::TempDir dir;
  std::string text = trms::testing::Slurp(SourcePath("data/controllers/default.yaml"));
  const std::string path = dir.Write(
      "c.yaml", text + "tuning:\n  R_min: [0.2, 0.9]\n  R_max: [2, 50]\n"
                       "  c_hat_filter: [0.05, 0.3]\n  reference_filter: [0, 0.4]\n");
  TuningBounds b;
  LoadTuningBounds(path, &b);
  b.Resolve(LoadControllerConfig(path));
  EXPECT_NEAR(b.log10_r_min_lower, std::log10(0.2), 1e-15);
  EXPECT_NEAR(b.log10_r_max_upper, std::log10(50.0), 1e-15);
  EXPECT_EQ(b.c_hat_filter_lower, 0.05);
  EXPECT_EQ(b.reference_filter_upper, 0.4);
  std::string why;
  EXPECT_TRUE(b.IsValid(&why)) << why;
  const ControllerConfig hi =
      ConfigFromDecision(LoadControllerConfig(path), b, Eigen::VectorXd::Ones(kNumTuned));
  EXPECT_NEAR(hi.R_min, 0.9, 1e-12);
  EXPECT_NEAR(hi.R_max, 50, 1e-12);
  EXPECT_NEAR(hi.c_hat_filter, 0.3, 1e-15);
  EXPECT_NEAR(hi.reference_filter, 0.4, 1e-15);
  // An R_min range beyond 1 and a non-positive log bound are rejected.
  b.log10_r_min_upper = 0.5;
  EXPECT_FALSE(b.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("R_min"));
  const std::string bad = dir.Write("d.yaml", text + "tuning:\n  R_max: [0, 50]\n");
  try {
    LoadTuningBounds(bad, &b);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("d.yaml:"));
    EXPECT_THAT(e.what(), HasSubstr("tuning.R_max[0] = 0"));
  }
}

// A short tune (2 generations) on fig4 lowers the objective below the start's.
TEST(Tuning, ShortTuneOnFig4ImprovesTheStart) {
  const ControllerConfig start = LoadControllerConfig(SourcePath("data/controllers/default.yaml"));
  const Scenario fig4 = LoadScenario(SourcePath("data/scenarios/fig4.yaml"));
  TuningOptions o;
  o.budget = 20;
  o.threads = 2;
  o.seed = 3;
  const TuningResult r = Tune(NominalParameters(), start, {fig4}, o);
  EXPECT_EQ(r.evaluations, 20);
  EXPECT_LT(r.best_cost, r.start_cost);
  EXPECT_GT(r.improvement_percent, 0.0);
  ASSERT_EQ(r.best_metrics.size(), 1u);
  EXPECT_TRUE(r.best_metrics[0].ok);
  std::printf("fig4 short tune: %.5g -> %.5g, %lld failed\n", r.start_cost, r.best_cost,
              static_cast<long long>(r.failed_evaluations));
  // Failed candidates are counted per generation and in all.
  ASSERT_EQ(r.failed_per_generation.size(), r.history.size());
  int64_t failed = 0;
  for (int f : r.failed_per_generation) failed += f;
  EXPECT_EQ(failed, r.failed_evaluations);
  EXPECT_LE(r.failed_evaluations, r.evaluations);
}

TEST(Tuning, SameSeedSameResultForOneAndTwoThreads) {
  const ControllerConfig start = LoadControllerConfig(SourcePath("data/controllers/default.yaml"));
  trms::testing::TempDir dir;
  const Scenario sc = LoadScenario(dir.Write(
      "s.yaml",
      "name: short\nduration: 8\nx0: hover\ntransient: 2\n"
      "reference:\n  alpha_v: [{type: sine, amplitude: 0.2, period: 8}]\n"
      "  alpha_h: [{type: sine, amplitude: 0.3, period: 10}]\n"
      "disturbance:\n  d_v: [{type: constant, value: 0}]\n  d_h: [{type: constant, value: 0}]\n"));
  TuningOptions o;
  o.budget = 20;
  o.seed = 9;
  o.threads = 1;
  const TuningResult a = Tune(NominalParameters(), start, {sc}, o);
  o.threads = 2;
  const TuningResult b = Tune(NominalParameters(), start, {sc}, o);
  EXPECT_EQ(a.best_cost, b.best_cost);
  EXPECT_EQ(a.best.Q, b.best.Q);
  EXPECT_EQ(a.best.R, b.best.R);
  EXPECT_EQ(a.best.mu, b.best.mu);
  EXPECT_EQ(a.best.gamma, b.best.gamma);
  ASSERT_EQ(a.history.size(), b.history.size());
  for (size_t g = 0; g < a.history.size(); ++g) {
    EXPECT_EQ(a.history[g].median_cost, b.history[g].median_cost);
  }
}

TEST(Tuning, FailedRunsGetRankedFinitePenalties) {
  const ControllerConfig start = LoadControllerConfig(SourcePath("data/controllers/default.yaml"));
  trms::testing::TempDir dir;
  auto flip_at = [&](double t) {
    return LoadScenario(dir.Write(
        "f.yaml", "name: flip\nduration: 10\nx0: hover\ntransient: 1\n"
                  "reference:\n  alpha_v: [{type: constant, value: 0}]\n"
                  "  alpha_h: [{type: constant, value: 0}]\n"
                  "disturbance:\n  d_v: [{type: step, amplitude: 0.5, time: " +
                      std::to_string(t) + "}]\n  d_h: [{type: constant, value: 0}]\n"));
  };
  TuningOptions o;
  o.bounds.Resolve(start);
  const double early = EvaluateTuningObjective(NominalParameters(), start, {flip_at(1)}, {}, o);
  const double late = EvaluateTuningObjective(NominalParameters(), start, {flip_at(6)}, {}, o);
  EXPECT_TRUE(std::isfinite(early));
  EXPECT_GE(late, kFailurePenalty);
  EXPECT_GT(early, late);  // earlier failure = worse
}

TEST(Tuning, BadInputRejected) {
  const ControllerConfig start = LoadControllerConfig(SourcePath("data/controllers/default.yaml"));
  const Scenario fig4 = LoadScenario(SourcePath("data/scenarios/fig4.yaml"));
  TuningOptions o;
  EXPECT_THROW(Tune(NominalParameters(), start, {}, o), InputError);
  o.budget = 0;
  try {
    Tune(NominalParameters(), start, {fig4}, o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("`budget`"));  // the field; the CLI names its flag
  }
  o = TuningOptions();
  o.bounds.mu_lower = 0.9;
  o.bounds.mu_upper = 0.5;
  try {
    Tune(NominalParameters(), start, {fig4}, o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("mu"));
  }
  o = TuningOptions();
  o.bounds.log10_q_lower[0] = 3;
  o.bounds.log10_q_upper[0] = 1;
  EXPECT_THROW(Tune(NominalParameters(), start, {fig4}, o), InputError);
  o = TuningOptions();
  o.robust = 3;
  EXPECT_THROW(Tune(NominalParameters(), start, {fig4}, o), InputError);
}

// Robust tuning: every candidate on K plants drawn from an identification
// report's covariance; the worst-case statistic is never below the mean.
TEST(Tuning, RobustOverDrawnPlants) {
  trms::testing::TempDir dir;
  const Parameters p = NominalParameters();
  nlohmann::json rep;
  // Table I's keys: a torque-input model's report has no kum, kut, *_neg.
  for (int i = 0; i < kFirstStructural; ++i) rep["parameters"][ParameterTable()[i].name]["estimate"] = p[i];
  // 5 % standard deviation on the thrust coefficients and the pitch inertia.
  rep["free_parameters"] = {"a1", "kfv", "kfh"};
  const double sa = 0.05 * p.a1, sv = 0.05 * p.kfv, sh = 0.05 * p.kfh;
  rep["covariance"] = {{sa * sa, 0, 0}, {0, sv * sv, 0}, {0, 0, sh * sh}};
  const std::string report = dir.Write("report.json", rep.dump());
  const ControllerConfig start = LoadControllerConfig(SourcePath("data/controllers/default.yaml"));
  const Scenario sc = LoadScenario(dir.Write("s.yaml", trms::testing::kShortScenario));
  TuningOptions o;
  o.bounds.Resolve(start);
  o.robust = 3;
  o.seed = 4;
  o.distribution = LoadPlantDistribution(report);
  const std::vector<Parameters> plants = TuningPlants(o);
  ASSERT_EQ(plants.size(), 3u);
  EXPECT_NE(plants[0].kfv, plants[1].kfv);  // really different plants
  const double mean = EvaluateTuningObjective(p, start, {sc}, plants, o);
  o.robust_statistic = RobustStatistic::kWorst;
  const double worst = EvaluateTuningObjective(p, start, {sc}, plants, o);
  EXPECT_TRUE(std::isfinite(mean));
  EXPECT_GE(worst, mean);
  EXPECT_LT(worst, kFailurePenalty);  // the default copes with +-5 % on every draw
  o.robust_statistic = RobustStatistic::kMean;
  o.budget = 20;
  o.threads = 2;
  const TuningResult r = Tune(p, start, {sc}, o);
  EXPECT_DOUBLE_EQ(r.start_cost, mean);
  EXPECT_LE(r.best_cost, r.start_cost);
}

// A controller designed on a torque model outputs torques: plants that read
// volts (a voltage model's report, a scenario's voltage plant) are refused
// before any run, naming their source; the library checks what the CLI does.
TEST(Tuning, PlantsMustTakeTheModelsInput) {
  trms::testing::TempDir dir;
  const Parameters v = LoadParameters(SourcePath("data/params/voltage_example.yaml"));
  nlohmann::json rep;
  for (int i = 0; i < kNumParameters; ++i) {
    if (v.structure.IsActive(i)) rep["parameters"][ParameterTable()[i].name]["estimate"] = v[i];
  }
  rep["free_parameters"] = {"kum"};
  rep["covariance"] = {{1e-8}};
  const std::string report = dir.Write("volts.json", rep.dump());
  const ControllerConfig start = LoadControllerConfig(SourcePath("data/controllers/default.yaml"));
  const Scenario sc = LoadScenario(dir.Write("s.yaml", trms::testing::kShortScenario));
  TuningOptions o;
  o.robust = 2;
  o.budget = 10;
  o.distribution = LoadPlantDistribution(report);
  EXPECT_EQ(o.distribution->estimate.structure.input, InputKind::kVoltage);
  try {
    Tune(NominalParameters(), start, {sc}, o);
    ADD_FAILURE() << "a voltage plant under a torque model was tuned";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr(report));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("voltage-input plant"));
  }
  // The voltage model with its own report runs.
  const ControllerConfig vstart = LoadControllerConfig(SourcePath("data/controllers/voltage.yaml"));
  EXPECT_NO_THROW(Tune(v, vstart, {sc}, o));
}

TEST(Tuning, BoundsFromTheControllerFilesTuningSection) {
  trms::testing::TempDir dir;
  const std::string base = trms::testing::Slurp(SourcePath("data/controllers/default.yaml"));
  const std::string good = dir.Write(
      "good.yaml", base + "tuning:\n  Q_lower: [1, 1, 0.1, 0.1, 1e-10, 1e-10]\n"
                          "  Q_upper: [1e3, 1e3, 100, 100, 1e-6, 1e-6]\n  mu: [0.6, 0.99]\n");
  EXPECT_NO_THROW(LoadControllerConfig(good));  // the controller ignores the section
  TuningBounds b;
  LoadTuningBounds(good, &b);
  EXPECT_DOUBLE_EQ(b.log10_q_lower[0], 0.0);
  EXPECT_DOUBLE_EQ(b.log10_q_upper[2], 2.0);
  EXPECT_DOUBLE_EQ(b.mu_lower, 0.6);
  EXPECT_DOUBLE_EQ(b.mu_upper, 0.99);
  EXPECT_TRUE(std::isnan(b.log10_r_lower[0]));  // not given: the start's -3 decades later
  EXPECT_DOUBLE_EQ(b.gamma_upper, 10.0);
  struct Case {
    std::string section, expect;
  };
  const Case bad[] = {{"tuning:\n  Q_min: [1, 1, 1, 1, 1, 1]\n", "Q_min"},
                      {"tuning:\n  R_lower: [1, 2, 3]\n", "tuning.R_lower: expected 2 numbers"},
                      {"tuning:\n  R_upper: [1, -2]\n", "tuning.R_upper[1]"},
                      {"tuning:\n  gamma: [2, x]\n", "gamma"},
                      {"tuning: 3\n", "tuning: expected a map"}};
  for (const Case& c : bad) {
    const std::string f = dir.Write("bad.yaml", base + c.section);
    TuningBounds bb;
    try {
      LoadTuningBounds(f, &bb);
      ADD_FAILURE() << c.section;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(c.expect)) << c.section;
      EXPECT_THAT(e.what(), HasSubstr("bad.yaml:")) << c.section;
    }
  }
}

}  // namespace
}  // namespace tuning_test
}  // namespace trms
