// `trms pipeline` on a tiny data set (one short simulated log, one short
// scenario), and the bad input every subcommand must reject the same way:
// missing, unreadable (a folder), empty files.
#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"

namespace trms {
namespace pipeline_cli_test {
namespace {

using ::testing::HasSubstr;
using trms::testing::RunTrms;
using trms::testing::Slurp;
using trms::testing::SourcePath;
using trms::testing::TempDir;
namespace fs = std::filesystem;

const std::string kModel = trms::testing::Table1Path();
const std::string kController = trms::testing::DefaultControllerPath();
const std::string kShort = std::string(trms::testing::kShortScenario) +
                           "thresholds:\n  rmse_after_transient: {alpha_v: 0.2, alpha_h: 0.3}\n";

TEST(PipelineCli, IdentifyTuneValidateAndOneSummary) {
  TempDir dir;
  fs::create_directories(dir.File("logs"));
  fs::create_directories(dir.File("scenarios"));
  // The model's own 20 s PRBS experiment with noise, as a rig's log.
  const auto sim = RunTrms("simulate --params " + SourcePath("data/params/true_example.yaml") +
                               " --excitation prbs --duration 20 --seed 2 --noise 0.001 --no-plot "
                               "--out " + dir.File("logs/train_prbs.csv"),
                           dir);
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  dir.Write("scenarios/short.yaml", kShort);
  // An encoder-only scenario: validated with --estimator's EKF.
  std::string enc = kShort;
  enc.replace(enc.find("name: short"), 11, "name: short_enc");
  dir.Write("scenarios/short_enc.yaml",
            enc + "measurement: {channels: [alpha_v, alpha_h], quantization: "
                     "{counts_per_rev: 2048}}\n");
  const auto r = RunTrms("pipeline --logs " + dir.File("logs") + " --params " + kModel +
                             " --controller " + kController + " --estimator " +
                             SourcePath("data/controllers/encoders.yaml") + " --scenarios " +
                             dir.File("scenarios") + " --tune-on short --budget 10 "
                             "--monte-carlo 2 --no-plots --out " + dir.File("out"),
                         dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("identify"));
  EXPECT_THAT(r.out, HasSubstr("tune"));
  EXPECT_THAT(r.out, HasSubstr("validate"));
  EXPECT_THAT(r.out, HasSubstr("summary.md"));
  for (const char* f : {"identify/fit.yaml", "identify/report.json", "tune/tuned.yaml",
                        "tune/report.json", "validate/report.json", "validate/report.md",
                        "summary.md"}) {
    EXPECT_TRUE(fs::exists(dir.File("out/" + std::string(f)))) << f;
  }
  const std::string summary = Slurp(dir.File("out/summary.md"));
  EXPECT_THAT(summary, HasSubstr("validate/report.md"));
  EXPECT_THAT(summary, HasSubstr("| short |"));
  const nlohmann::json v = nlohmann::json::parse(Slurp(dir.File("out/validate/report.json")));
  EXPECT_EQ(v["scenarios"]["short"]["rh_lqr"]["monte_carlo"]["runs"].get<int>(), 2);
  EXPECT_TRUE(v["scenarios"]["short_enc"]["rh_lqr"]["estimation_rmse"]["alpha_v"].is_number());
  EXPECT_TRUE(v["scenarios"]["short_enc"].contains("rh_lqr_full_state"));
  EXPECT_FALSE(v["scenarios"]["short"].contains("rh_lqr_full_state"));
  EXPECT_THAT(summary, HasSubstr("`short_enc` measures only some channels: the tuned controller ran "
                                 "the estimator of"));
  EXPECT_TRUE(fs::exists(dir.File("out/validate/stdout.txt")));
  EXPECT_THAT(r.out, HasSubstr("trms pipeline: " + dir.File("out")));
  // The reports and the stage logs on stderr name the folder the user asked
  // for, never the staging folder the run wrote into before it was swapped in.
  EXPECT_EQ(r.err.find(".tmp-"), std::string::npos) << r.err;
  for (const auto& e : fs::recursive_directory_iterator(dir.File("out"))) {
    if (!e.is_regular_file() || e.path().extension() == ".png") continue;
    EXPECT_EQ(Slurp(e.path().string()).find(".tmp-"), std::string::npos) << e.path();
  }
  EXPECT_THAT(Slurp(dir.File("out/validate/report.json")), HasSubstr(dir.File("out/identify/fit.yaml")));

  // A rerun that fails in a later stage (a start controller tune rejects)
  // leaves the previous folder as it was, and no temporary folder.
  const std::string bad = dir.Write("bad.yaml", Slurp(kController) + "tuning:\n  mu: [0.99, 0.6]\n");
  const auto again = RunTrms("pipeline --logs " + dir.File("logs") + " --params " + kModel +
                                 " --controller " + bad + " --scenarios " + dir.File("scenarios") +
                                 " --tune-on short --budget 10 --monte-carlo 0 --no-plots --out " +
                                 dir.File("out"),
                             dir);
  EXPECT_EQ(again.exit_code, 2) << again.err;
  EXPECT_EQ(Slurp(dir.File("out/summary.md")), summary);
  for (const auto& e : fs::directory_iterator(dir.path())) {
    EXPECT_EQ(e.path().filename().string().find(".out.tmp-"), std::string::npos) << e.path();
  }
}

TEST(PipelineCli, BadFoldersAndFlagsExitTwo) {
  TempDir dir;
  fs::create_directories(dir.File("empty"));
  struct Case {
    std::string args, expect;
  };
  const Case cases[] = {
      {"pipeline --logs " + dir.File("nope") + " --out " + dir.File("o1"), "nope"},
      {"pipeline --logs " + dir.File("empty") + " --out " + dir.File("o2"), "no training log"},
      {"pipeline --scenarios " + dir.File("empty") + " --logs " + SourcePath("data/logs") +
           " --out " + dir.File("o3"),
       "no scenario file"},
      {"pipeline --logs " + SourcePath("data/logs") + " --scenarios " +
           SourcePath("data/scenarios") + " --tune-on fig9 --out " + dir.File("o4"),
       "fig9"},
      {"pipeline --budget x --out " + dir.File("o5"), "--budget"},
      {"pipeline", "--out"},
  };
  for (const Case& c : cases) {
    const auto r = RunTrms(c.args, dir);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.out << r.err;
    EXPECT_THAT(r.err + r.out, HasSubstr(c.expect)) << c.args;
  }
  for (int i = 1; i <= 5; ++i) {
    EXPECT_FALSE(fs::exists(dir.File("o" + std::to_string(i) + "/summary.md"))) << i;
  }
}

// The stages run in-process: a stage's bad input is the subcommand's error line
// and exit 2, and the pipeline stops there (here: identify with a parameter
// file outside the domain). The output folder is swapped in only when the
// run completes, so the failed run leaves nothing behind.
TEST(PipelineCli, AFailingStageIsTheSubcommandsErrorAndStopsThePipeline) {
  TempDir dir;
  const std::string bad = dir.Write(
      "bad.yaml", Slurp(kModel).replace(Slurp(kModel).find("\na1:"), 4, "\na1: -1 #"));
  const auto r = RunTrms("pipeline --logs " + SourcePath("data/logs") + " --params " + bad +
                             " --controller " + kController + " --scenarios " +
                             SourcePath("data/scenarios") + " --no-plots --out " + dir.File("out"),
                         dir);
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  EXPECT_THAT(r.err, HasSubstr("== trms pipeline: identify"));
  EXPECT_THAT(r.err, HasSubstr("trms: error: "));
  EXPECT_THAT(r.err, HasSubstr("bad.yaml"));
  EXPECT_THAT(r.err, HasSubstr("identification failed (exit 2): stopping"));
  EXPECT_THAT(r.err, ::testing::Not(HasSubstr("== trms pipeline: tune")));
  EXPECT_FALSE(fs::exists(dir.File("out/identify/fit.yaml")));
  EXPECT_FALSE(fs::exists(dir.File("out/summary.md")));
  EXPECT_FALSE(fs::exists(dir.File("out")));
}

// Every subcommand that reads a file: a missing file, a folder where a file is
// expected (unreadable as a file) and an empty file exit 2 naming the path,
// and write no output.
TEST(EveryCommand, MissingUnreadableAndEmptyInputsExitTwoNamingThePath) {
  TempDir dir;
  const std::string empty = dir.Write("empty.txt", "");
  fs::create_directories(dir.File("folder.txt"));
  const std::string sc = dir.Write("short.yaml", kShort);
  // {command with BAD where the bad path goes, its output file}
  const std::vector<std::pair<std::string, std::string>> commands = {
      {"simulate --params BAD --excitation prbs --out OUT", "out.csv"},
      {"simulate --params " + kModel + " --inputs BAD --out OUT", "out.csv"},
      {"identify --params BAD --log " + SourcePath("data/logs/train_prbs.csv") + " --out OUT",
       "fit.yaml"},
      {"identify --params " + kModel + " --log BAD --out OUT", "fit.yaml"},
      {"care --in BAD --out OUT", "x.json"},
      {"validate --model BAD --controller " + kController + " --scenario " + sc + " --out OUT",
       "val"},
      {"validate --model " + kModel + " --controller BAD --scenario " + sc + " --out OUT", "val"},
      {"validate --model " + kModel + " --controller " + kController + " --scenario BAD --out OUT",
       "val"},
      {"tune --model BAD --controller " + kController + " --scenario " + sc + " --out OUT",
       "tuned.yaml"},
      {"tune --model " + kModel + " --controller BAD --scenario " + sc + " --out OUT",
       "tuned.yaml"},
      {"tune --model " + kModel + " --controller " + kController + " --scenario BAD --out OUT",
       "tuned.yaml"},
  };
  const std::string bads[] = {dir.File("missing.txt"), dir.File("folder.txt"), empty};
  for (const auto& [command, out_name] : commands) {
    for (const std::string& bad : bads) {
      std::string args = command;
      args.replace(args.find("BAD"), 3, bad);
      const std::string out = dir.File(out_name);
      args.replace(args.find("OUT"), 3, out);
      const auto r = RunTrms(args, dir);
      EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.out << r.err;
      EXPECT_THAT(r.err, HasSubstr(bad)) << args;
      EXPECT_THAT(r.err, HasSubstr("trms: error:")) << args;
      EXPECT_FALSE(fs::exists(out) && fs::is_regular_file(out)) << args;
      EXPECT_FALSE(fs::exists(out + "/report.json")) << args;
    }
  }
}

TEST(EveryCommand, UnknownFlagsAndMissingRequiredFlagsExitTwo) {
  TempDir dir;
  for (const char* command : {"simulate", "identify", "care", "validate", "tune", "pipeline"}) {
    const auto bad = RunTrms(std::string(command) + " --frobnicate 3", dir);
    EXPECT_EQ(bad.exit_code, 2) << command << ": " << bad.err;
    EXPECT_FALSE(bad.err.empty()) << command;  // CLI11 names the first problem it finds
    const auto none = RunTrms(command, dir);  // every command has a required flag
    EXPECT_EQ(none.exit_code, 2) << command << ": " << none.err;
    EXPECT_THAT(none.err, HasSubstr("required")) << command;
    const auto help = RunTrms(std::string(command) + " --help", dir);
    EXPECT_EQ(help.exit_code, 0) << command;
    EXPECT_THAT(help.out, HasSubstr("--out")) << command;
  }
  EXPECT_EQ(RunTrms("fly", dir).exit_code, 2);
}

}  // namespace
}  // namespace pipeline_cli_test
}  // namespace trms
