#include "trms/tracking_validation.h"
#include "trms/validation_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "../identify/test_util.h"
#include "trms/errors.h"

namespace trms {
namespace tracking_validation_test {
namespace {

using ::testing::HasSubstr;
using trms::testing::SourcePath;
using trms::testing::TempDir;

Scenario Short(const std::string& text, const TempDir& dir, const std::string& name = "s.yaml") {
  return LoadScenario(dir.Write(name, text));
}

const char* kShortFig4 =
    "name: short\nduration: 12\nx0: hover\ntransient: 4\n"
    "reference:\n  alpha_v: [{type: sine, amplitude: 0.2, period: 20}]\n"
    "  alpha_h: [{type: sine, amplitude: 0.5, period: 30}]\n"
    "disturbance:\n  d_v: [{type: sine, amplitude: 0.004, period: 7}]\n"
    "  d_h: [{type: sine, amplitude: 0.002, period: 11, phase: 1}]\n";

TEST(Validation, MetricValueNamesAndValues) {
  TempDir dir;
  const Scenario sc = Short(kShortFig4, dir);
  const Parameters model = NominalParameters();
  const ControllerConfig cfg = LoadControllerConfig(SourcePath("data/controllers/default.yaml"));
  ValidationOptions o;
  o.threads = 1;
  const ValidationReport r = RunValidation(model, cfg, {sc}, o);
  ASSERT_EQ(r.scenarios.size(), 1u);
  const RunSummary& run = r.scenarios[0].tested.run;
  ASSERT_EQ(run.status, ClosedLoopStatus::kSuccess) << run.failure;
  EXPECT_EQ(run.controller, "rh_lqr");
  EXPECT_EQ(r.scenarios[0].baseline.run.controller, "lqr_hover");
  // The shipped controller runs the trajectory-aware target: the paper's
  // mode of the same file is reported beside it, on the same scenario.
  ASSERT_EQ(cfg.reference_mode, ReferenceMode::kTrajectory);
  const RunSummary& paper = r.scenarios[0].paper.run;
  EXPECT_EQ(paper.controller, "rh_lqr_paper");
  ASSERT_EQ(paper.status, ClosedLoopStatus::kSuccess) << paper.failure;
  EXPECT_NE(*MetricValue(paper, "rmse_after_transient", "alpha_h"),
            *MetricValue(run, "rmse_after_transient", "alpha_h"));
  EXPECT_EQ(r.scenarios[0].paper.traces.controller, "rh_lqr_paper");
  const double rmse = *MetricValue(run, "rmse_after_transient", "alpha_v");
  EXPECT_DOUBLE_EQ(rmse, run.metrics.after_transient.channels[0].rmse);
  EXPECT_GT(rmse, 0.0);
  EXPECT_LT(rmse, 0.2);
  EXPECT_FALSE(MetricValue(run, "rmse", "tau_m").has_value());
  EXPECT_FALSE(MetricValue(run, "speed", "alpha_v").has_value());
  EXPECT_TRUE(MetricValue(run, "saturations", "total").has_value());
  EXPECT_TRUE(MetricValue(run, "step_time", "p99").has_value());
  // JSON has the interface keys.
  const nlohmann::json j = ValidationReportToJson(r);
  for (const char* c : {"rh_lqr", "rh_lqr_paper", "lqr_hover"}) {
    for (const char* m : {"rmse", "rmse_after_transient", "max_abs_error_after_transient"}) {
      for (const char* ch : {"alpha_v", "alpha_h"}) {
        EXPECT_TRUE(j["scenarios"]["short"][c][m][ch].is_number()) << c << " " << m << " " << ch;
      }
    }
    EXPECT_TRUE(j["scenarios"]["short"][c]["passed"].is_boolean());
  }
}

// A tested controller already in the paper's mode gets no second paper run.
TEST(Validation, NoPaperEntryForAPaperModeController) {
  TempDir dir;
  const Scenario sc = Short(kShortFig4, dir);
  ControllerConfig cfg = LoadControllerConfig(SourcePath("data/controllers/default.yaml"));
  cfg.reference_mode = ReferenceMode::kPaper;
  ValidationOptions o;
  o.threads = 1;
  const ValidationReport r = RunValidation(NominalParameters(), cfg, {sc}, o);
  EXPECT_TRUE(r.scenarios[0].paper.run.controller.empty());
  const nlohmann::json j = ValidationReportToJson(r);
  EXPECT_FALSE(j["scenarios"]["short"].contains("rh_lqr_paper"));
  EXPECT_TRUE(j["scenarios"]["short"].contains("rh_lqr"));
}

TEST(Validation, ImpossibleThresholdFailsWithTheMetricNamed) {
  TempDir dir;
  const Scenario sc = Short(std::string(kShortFig4) +
                                "thresholds:\n  rmse_after_transient: {alpha_v: 1e-9}\n",
                            dir);
  const ControllerConfig cfg = LoadControllerConfig(SourcePath("data/controllers/default.yaml"));
  ValidationOptions o;
  const ValidationReport r = RunValidation(NominalParameters(), cfg, {sc}, o);
  EXPECT_FALSE(r.all_passed);
  ASSERT_FALSE(r.scenarios[0].tested.run.threshold_failures.empty());
  EXPECT_THAT(r.scenarios[0].tested.run.threshold_failures[0],
              HasSubstr("rmse_after_transient.alpha_v"));
}

TEST(Validation, UnknownThresholdNameIsAnInputError) {
  TempDir dir;
  const Scenario sc = Short(std::string(kShortFig4) + "thresholds:\n  rmse: {pitch: 0.1}\n", dir);
  const ControllerConfig cfg = LoadControllerConfig(SourcePath("data/controllers/default.yaml"));
  try {
    RunValidation(NominalParameters(), cfg, {sc}, ValidationOptions());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("rmse.pitch"));
    EXPECT_THAT(e.what(), HasSubstr("s.yaml"));
  }
}

TEST(Validation, DivergingPlantIsAFailedScenarioWithItsCause) {
  TempDir dir;
  // A pitch torque no input can hold: the beam goes over the top.
  const Scenario sc = Short(
      "name: flip\nduration: 10\nx0: hover\ntransient: 1\n"
      "reference:\n  alpha_v: [{type: constant, value: 0}]\n  alpha_h: [{type: constant, value: 0}]\n"
      "disturbance:\n  d_v: [{type: step, amplitude: 0.5, time: 1}]\n"
      "  d_h: [{type: constant, value: 0}]\n",
      dir);
  const ControllerConfig cfg = LoadControllerConfig(SourcePath("data/controllers/default.yaml"));
  const ValidationReport r = RunValidation(NominalParameters(), cfg, {sc}, ValidationOptions());
  const RunSummary& run = r.scenarios[0].tested.run;
  EXPECT_NE(run.status, ClosedLoopStatus::kSuccess);
  EXPECT_FALSE(run.passed);
  EXPECT_FALSE(run.failure.empty());
  EXPECT_FALSE(r.all_passed);
  const nlohmann::json j = ValidationReportToJson(r);
  EXPECT_TRUE(j["scenarios"]["flip"]["rh_lqr"]["failure"].is_string());
  EXPECT_TRUE(j["scenarios"]["flip"]["rh_lqr"]["rmse"]["alpha_v"].is_null());  // never NaN
  const std::string dump = j.dump();
  EXPECT_EQ(dump.find("NaN"), std::string::npos);
}

TEST(Validation, MonteCarloIndependentOfThreadCount) {
  TempDir dir;
  const Scenario sc = Short(kShortFig4, dir);
  nlohmann::json rep;
  const Parameters p = NominalParameters();
  // Table I's keys: a torque-input model's report has no kum, kut, *_neg.
  for (int i = 0; i < kFirstStructural; ++i) rep["parameters"][ParameterTable()[i].name]["estimate"] = p[i];
  rep["free_parameters"] = {"a1", "b1", "kfv"};
  rep["covariance"] = {{1e-6, 0, 0}, {0, 4e-6, 0}, {0, 0, 1e-14}};
  const std::string report = dir.Write("report.json", rep.dump());
  const ControllerConfig cfg = LoadControllerConfig(SourcePath("data/controllers/default.yaml"));
  ValidationOptions o;
  o.monte_carlo = 3;
  o.distribution = LoadPlantDistribution(report);
  o.seed = 5;
  auto strip = [](nlohmann::json j) {
    j.erase("wall_time_s");
    j.erase("threads");
    for (auto& [name, s] : j["scenarios"].items()) {
      for (const char* c : {"rh_lqr", "rh_lqr_paper", "lqr_hover"}) {
        s[c].erase("wall_time_s");
        s[c].erase("step_time_s");
      }
    }
    return j;
  };
  o.threads = 1;
  const nlohmann::json a = strip(ValidationReportToJson(RunValidation(p, cfg, {sc}, o)));
  o.threads = 2;
  const nlohmann::json b = strip(ValidationReportToJson(RunValidation(p, cfg, {sc}, o)));
  EXPECT_EQ(a.dump(), b.dump());
  EXPECT_EQ(a["scenarios"]["short"]["rh_lqr"]["monte_carlo"]["runs"], 3);
  EXPECT_TRUE(a["scenarios"]["short"]["rh_lqr"]["monte_carlo"]["metrics"]["rmse_after_transient"]
                  ["alpha_v"]["p95"].is_number());
}

TEST(Validation, OptionsChecked) {
  ValidationOptions o;
  o.monte_carlo = 5;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("`distribution`"));  // the field; the CLI names --report-from
  EXPECT_THROW(RunValidation(NominalParameters(), ControllerConfig(), {}, ValidationOptions()),
               InputError);
}

}  // namespace
}  // namespace tracking_validation_test
}  // namespace trms
