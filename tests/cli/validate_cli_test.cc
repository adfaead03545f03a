// `trms validate`: the real binary on short scenarios in temporary folders.
#include <cmath>
#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"

namespace trms {
namespace validate_cli_test {
namespace {

using ::testing::HasSubstr;
using trms::testing::RunTrms;
using trms::testing::Slurp;
using trms::testing::SourcePath;
using trms::testing::TempDir;
namespace fs = std::filesystem;

const std::string kModel = trms::testing::Table1Path();
const std::string kController = trms::testing::DefaultControllerPath();

// 12 s of fig4's signals from hover: a few hundred milliseconds per run.
const char* const kShort =
    "name: short\nduration: 12\nx0: hover\ntransient: 4\n"
    "reference:\n  alpha_v: [{type: sine, amplitude: 0.2, period: 20}]\n"
    "  alpha_h: [{type: sine, amplitude: 0.5, period: 30}]\n"
    "disturbance:\n  d_v: [{type: sine, amplitude: 0.004, period: 7}]\n"
    "  d_h: [{type: sine, amplitude: 0.002, period: 11, phase: 1}]\n";

std::string Validate(const std::string& scenario, const std::string& out,
                     const std::string& extra = "") {
  return "validate --model " + kModel + " --controller " + kController + " --scenario " +
         scenario + " --out " + out + " --no-plots --quiet " + extra;
}

TEST(ValidateCli, HelpListsTheFlags) {
  TempDir dir;
  const auto r = RunTrms("validate --help", dir);
  EXPECT_EQ(r.exit_code, 0);
  for (const char* flag : {"--model", "--controller", "--scenario", "--plant", "--monte-carlo",
                           "--report-from", "--seed", "--out", "--threads"}) {
    EXPECT_THAT(r.out, HasSubstr(flag));
  }
}

// --accurate: the plant by CVODE at rtol 1e-10 instead of Dormand-Prince. On
// this scenario the two agree on every reported metric of the baseline to
// 1e-6 relative and on the verdict (the adaptive loop's own sensitivity:
// closed_loop_test.cc).
TEST(ValidateCli, AccurateModeAgreesWithTheDefaultIntegrator) {
  TempDir dir;
  const std::string sc = dir.Write("short.yaml", std::string(kShort) +
                                                     "thresholds:\n  rmse_after_transient: "
                                                     "{alpha_v: 0.05, alpha_h: 0.1}\n");
  const auto fast = RunTrms(Validate(sc, dir.File("fast")), dir);
  const auto accurate = RunTrms(Validate(sc, dir.File("accurate"), "--accurate"), dir);
  ASSERT_EQ(fast.exit_code, 0) << fast.err;
  ASSERT_EQ(accurate.exit_code, 0) << accurate.err;
  const nlohmann::json a = nlohmann::json::parse(Slurp(dir.File("fast/report.json")));
  const nlohmann::json b = nlohmann::json::parse(Slurp(dir.File("accurate/report.json")));
  for (const char* ch : {"alpha_v", "alpha_h"}) {
    const double x = a["scenarios"]["short"]["lqr_hover"]["rmse_after_transient"][ch];
    const double y = b["scenarios"]["short"]["lqr_hover"]["rmse_after_transient"][ch];
    EXPECT_NEAR(x, y, 1e-6 * y) << ch;
    EXPECT_EQ(a["scenarios"]["short"]["rh_lqr"]["passed"], b["scenarios"]["short"]["rh_lqr"]["passed"]);
  }
}

TEST(ValidateCli, ReportTracesAndVerdict) {
  TempDir dir;
  const std::string sc = dir.Write("short.yaml", std::string(kShort) +
                                                     "thresholds:\n  rmse_after_transient: "
                                                     "{alpha_v: 0.05, alpha_h: 0.1}\n");
  const auto r = RunTrms(Validate(sc, dir.File("out")), dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("verdict: PASS"));
  const nlohmann::json j = nlohmann::json::parse(Slurp(dir.File("out/report.json")));
  for (const char* c : {"rh_lqr", "lqr_hover"}) {
    for (const char* m : {"rmse", "rmse_after_transient", "max_abs_error_after_transient"}) {
      for (const char* ch : {"alpha_v", "alpha_h"}) {
        ASSERT_TRUE(j["scenarios"]["short"][c][m][ch].is_number()) << c << "." << m << "." << ch;
      }
    }
    EXPECT_TRUE(j["scenarios"]["short"][c]["passed"].is_boolean());
  }
  EXPECT_TRUE(j["scenarios"]["short"]["rh_lqr"]["passed"].get<bool>());
  EXPECT_LT(j["scenarios"]["short"]["rh_lqr"]["rmse_after_transient"]["alpha_v"].get<double>(),
            0.05);
  const std::string traces = Slurp(dir.File("out/traces_short_rh_lqr.csv"));
  EXPECT_EQ(traces.substr(0, traces.find('\n')),
            "t,w_alpha_v,w_alpha_h,alpha_v,alpha_h,dalpha_v,dalpha_h,omega_m,omega_t,tau_m,tau_t,"
            "d_v,d_h,R_1,R_2,events");
  EXPECT_TRUE(fs::exists(dir.File("out/traces_short_lqr_hover.csv")));
  EXPECT_THAT(Slurp(dir.File("out/report.md")), HasSubstr("| short | rh_lqr |"));
}

TEST(ValidateCli, ImpossibleThresholdExitsOneAndNamesIt) {
  TempDir dir;
  const std::string sc =
      dir.Write("short.yaml", std::string(kShort) + "thresholds:\n  max_abs_error: {alpha_h: 1e-6}\n");
  const auto r = RunTrms(Validate(sc, dir.File("out")), dir);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("max_abs_error.alpha_h"));
  EXPECT_THAT(r.out, HasSubstr("verdict: FAIL"));
  const nlohmann::json j = nlohmann::json::parse(Slurp(dir.File("out/report.json")));
  EXPECT_FALSE(j["all_passed"].get<bool>());
  EXPECT_FALSE(j["scenarios"]["short"]["passed"].get<bool>());
}

TEST(ValidateCli, DivergingPlantIsAFailedScenarioNotACrash) {
  TempDir dir;
  // A pitch torque far beyond what the main rotor can hold: the beam goes over.
  const std::string sc = dir.Write(
      "flip.yaml",
      "name: flip\nduration: 10\nx0: hover\ntransient: 1\n"
      "reference:\n  alpha_v: [{type: constant, value: 0}]\n  alpha_h: [{type: constant, value: 0}]\n"
      "disturbance:\n  d_v: [{type: step, amplitude: 0.5, time: 1}]\n"
      "  d_h: [{type: constant, value: 0}]\n");
  const auto r = RunTrms(Validate(sc, dir.File("out")), dir);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  const nlohmann::json j = nlohmann::json::parse(Slurp(dir.File("out/report.json")));
  EXPECT_TRUE(j["scenarios"]["flip"]["rh_lqr"]["failure"].is_string());
  EXPECT_FALSE(j["scenarios"]["flip"]["rh_lqr"]["failure"].get<std::string>().empty());
  EXPECT_EQ(Slurp(dir.File("out/report.json")).find("NaN"), std::string::npos);
  // stdout shows the failure, not a number for the missing metrics.
  EXPECT_THAT(r.out, HasSubstr("flip           rh_lqr     diverged             -            - FAIL"));
  EXPECT_EQ(r.out.find("nan"), std::string::npos);
}

TEST(ValidateCli, BrokenScenarioExitsTwoWithFileLineAndWritesNothing) {
  TempDir dir;
  const std::string sc = dir.Write("bad.yaml", std::string(kShort) + "wind: 3\n");
  const auto r = RunTrms(Validate(sc, dir.File("out")), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("bad.yaml:"));
  EXPECT_THAT(r.err, HasSubstr("wind"));
  EXPECT_FALSE(fs::exists(dir.File("out/report.json")));
}

TEST(ValidateCli, MissingEmptyAndUnreadableFilesAndBadFlagsExitTwo) {
  TempDir dir;
  const std::string sc = dir.Write("short.yaml", kShort);
  const std::string empty = dir.Write("empty.yaml", "");
  fs::create_directories(dir.File("a_folder.yaml"));
  struct Case {
    std::string args, expect;
  };
  const Case cases[] = {
      {Validate(dir.File("missing.yaml"), dir.File("o1")), "missing.yaml"},
      {Validate(empty, dir.File("o2")), "empty.yaml"},
      {Validate(dir.File("a_folder.yaml"), dir.File("o3")), "a_folder.yaml"},
      {"validate --model " + dir.File("nope.yaml") + " --controller " + kController +
           " --scenario " + sc + " --out " + dir.File("o4"),
       "nope.yaml"},
      {"validate --model " + kModel + " --controller " + empty + " --scenario " + sc + " --out " +
           dir.File("o5"),
       "empty.yaml"},
      {Validate(sc, dir.File("o6"), "--monte-carlo 3"), "--report-from"},
      {Validate(sc, dir.File("o7"), "--monte-carlo -1"), "--monte-carlo"},
      {Validate(sc, dir.File("o8"), "--seed banana"), "--seed"},
      {Validate(sc, dir.File("o9"), "--frobnicate"), "frobnicate"},
      {"validate --model " + kModel + " --controller " + kController + " --out " + dir.File("o10"),
       "--scenario"},
  };
  for (const Case& c : cases) {
    const auto r = RunTrms(c.args, dir);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.out << r.err;
    EXPECT_THAT(r.err + r.out, HasSubstr(c.expect)) << c.args;
  }
  for (int i = 1; i <= 10; ++i) {
    EXPECT_FALSE(fs::exists(dir.File("o" + std::to_string(i) + "/report.json"))) << i;
  }
}

TEST(ValidateCli, SameScenarioNameTwiceIsAnError) {
  TempDir dir;
  const std::string a = dir.Write("a.yaml", kShort), b = dir.Write("b.yaml", kShort);
  const auto r = RunTrms(Validate(a, dir.File("out"), "--scenario " + b), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("short"));
}

}  // namespace
}  // namespace validate_cli_test
}  // namespace trms

namespace trms {
namespace validate_cli_test {
namespace {

// A controller with a state estimator on a scenario with `measurement`: the
// run with the estimator beside the same controller on the full state
// (rh_lqr_full_state), the estimate's RMSE; a measurement of other channels
// than the estimator's is bad input (exit 2, naming file and keys, no report).
TEST(ValidateCli, EstimatorBesideTheFullStateAndMismatchedChannels) {
  TempDir dir;
  const std::string enc = SourcePath("data/controllers/encoders.yaml");
  const std::string sc = dir.Write(
      "short.yaml", std::string(kShort) +
                        "measurement: {channels: [alpha_v, alpha_h], quantization: "
                        "{counts_per_rev: 2048}}\n");
  const std::string cmd = "validate --model " + kModel + " --controller " + enc + " --scenario " +
                          sc + " --no-plots --quiet --out ";
  const auto r = RunTrms(cmd + dir.File("out"), dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("rh_lqr_full_state"));
  const nlohmann::json j = nlohmann::json::parse(Slurp(dir.File("out/report.json")));
  const auto& s = j["scenarios"]["short"];
  EXPECT_TRUE(s["rh_lqr_full_state"]["rmse_after_transient"]["alpha_v"].is_number());
  EXPECT_LT(s["rh_lqr"]["estimation_rmse"]["alpha_v"].get<double>(), 2 * M_PI / 2048);
  EXPECT_THAT(Slurp(dir.File("out/report.md")), HasSubstr("| short | rh_lqr_full_state |"));

  const std::string swapped = dir.Write(
      "swapped.yaml", std::string(kShort) + "measurement: {channels: [alpha_h, alpha_v]}\n");
  const auto bad = RunTrms("validate --model " + kModel + " --controller " + enc + " --scenario " +
                               swapped + " --no-plots --quiet --out " + dir.File("bad"),
                           dir);
  EXPECT_EQ(bad.exit_code, 2) << bad.out << bad.err;
  EXPECT_THAT(bad.err, HasSubstr("swapped.yaml:"));
  EXPECT_THAT(bad.err, HasSubstr("measurement.channels = [alpha_h, alpha_v]"));
  EXPECT_THAT(bad.err, HasSubstr("estimator.measured is [alpha_v, alpha_h]"));
  EXPECT_FALSE(fs::exists(dir.File("bad/report.json")));
}

// --estimator FILE: the controller runs FILE's estimator on the measured
// scenario; a file without an estimator is bad input naming file and key.
TEST(ValidateCli, EstimatorFlagGivesTheControllerAnEstimator) {
  TempDir dir;
  const std::string sc = dir.Write(
      "short.yaml", std::string(kShort) +
                        "measurement: {channels: [alpha_v, alpha_h], quantization: "
                        "{counts_per_rev: 2048}}\n");
  const std::string cmd = "validate --model " + kModel + " --controller " + kController +
                          " --scenario " + sc + " --no-plots --quiet --out ";
  const auto r = RunTrms(cmd + dir.File("out") + " --estimator " +
                             SourcePath("data/controllers/encoders.yaml"),
                         dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("rh_lqr_full_state"));
  const nlohmann::json j = nlohmann::json::parse(Slurp(dir.File("out/report.json")));
  EXPECT_TRUE(j["scenarios"]["short"]["rh_lqr"]["estimation_rmse"]["alpha_v"].is_number());
  EXPECT_THAT(j["estimator"].get<std::string>(), HasSubstr("encoders.yaml"));
  EXPECT_THAT(Slurp(dir.File("out/report.md")), HasSubstr("runs the estimator of"));

  const auto bad = RunTrms(cmd + dir.File("bad") + " --estimator " + kController, dir);
  EXPECT_EQ(bad.exit_code, 2) << bad.out << bad.err;
  EXPECT_THAT(bad.err, HasSubstr("--estimator: the file has no `estimator`"));
  EXPECT_FALSE(fs::exists(dir.File("bad/report.json")));
}

}  // namespace
}  // namespace validate_cli_test
}  // namespace trms
