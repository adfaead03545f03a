// Hostile but realistic use of every command (issue 15): outputs that never
// destroy anything, bounded resources, honest exit codes, messages that name
// the file, key and value and never echo raw bytes. README "Exit codes and
// outputs" states the policy these tests protect.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <regex>
#include <filesystem>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"

namespace trms {
namespace hostile_input_cli_test {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using trms::testing::RunTrms;
using trms::testing::Slurp;
using trms::testing::SourcePath;
using trms::testing::TempDir;
namespace fs = std::filesystem;

const std::string kModel = trms::testing::Table1Path();
const std::string kController = trms::testing::DefaultControllerPath();

std::string Scenario(const std::string& name, double duration, double transient) {
  return "name: " + name + "\nduration: " + std::to_string(duration) + "\nx0: hover\ntransient: " +
         std::to_string(transient) +
         "\nreference:\n  alpha_v: [{type: sine, amplitude: 0.2, period: 20}]\n"
         "  alpha_h: [{type: sine, amplitude: 0.5, period: 30}]\n"
         "disturbance:\n  d_v: [{type: constant, value: 0}]\n  d_h: [{type: constant, value: 0}]\n";
}

std::string Simulate(const std::string& extra, int duration = 2) {
  return "simulate --params " + kModel + " --excitation prbs --duration " +
         std::to_string(duration) + " " + extra;
}

std::string Validate(const std::string& scenarios, const std::string& out,
                     const std::string& extra = "") {
  return "validate --model " + kModel + " --controller " + kController + " " + scenarios +
         " --out " + out + " --no-plots --quiet " + extra;
}

std::string Tune(const std::string& scenario, const std::string& out, const std::string& extra,
                 int budget = 10) {
  return "tune --model " + kModel + " --controller " + kController + " --scenario " + scenario +
         " --budget " + std::to_string(budget) + " --quiet --out " + out + " " + extra;
}

std::string Pipeline(const std::string& extra) {
  return "pipeline --logs " + SourcePath("data/logs") + " --scenarios " +
         SourcePath("data/scenarios") + " --params " + kModel + " --controller " + kController +
         " " + extra;
}

// --- Outputs never destroy anything ---------------------------------------------

TEST(OutputPolicy, OutputEqualToInputIsRefused) {
  TempDir dir;
  ASSERT_EQ(RunTrms(Simulate("--no-plot --out " + dir.File("u.csv")), dir).exit_code, 0);
  const std::string log = Slurp(dir.File("u.csv"));
  // simulate --inputs U --out U
  auto r = RunTrms("simulate --params " + kModel + " --inputs " + dir.File("u.csv") +
                       " --no-plot --out " + dir.File("u.csv"),
                   dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("is also the input --inputs"));
  EXPECT_EQ(Slurp(dir.File("u.csv")), log);
  // identify --report = --log (also through another spelling of the path)
  r = RunTrms("identify --params " + kModel + " --log " + dir.File("u.csv") + " --out " +
                  dir.File("fit.yaml") + " --report " + dir.path().string() + "/./u.csv",
              dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--report"));
  EXPECT_EQ(Slurp(dir.File("u.csv")), log);
  EXPECT_FALSE(fs::exists(dir.File("fit.yaml")));
  // tune --out = --model, and = a scenario
  const std::string model = dir.Write("model.yaml", Slurp(kModel));
  const std::string sc = dir.Write("s.yaml", Scenario("s", 6, 2));
  r = RunTrms("tune --model " + model + " --controller " + kController + " --scenario " + sc +
                  " --budget 10 --out " + model,
              dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("is also the input --model"));
  EXPECT_EQ(Slurp(model), Slurp(kModel));
  r = RunTrms(Tune(sc, sc, ""), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(Slurp(sc), Scenario("s", 6, 2));
  // A hard link to an input is the same file.
  ASSERT_EQ(::link(model.c_str(), dir.File("alias.yaml").c_str()), 0);
  r = RunTrms(Tune(sc, dir.File("alias.yaml"), "--model " + model), dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(Slurp(model), Slurp(kModel));
}

TEST(OutputPolicy, TwoOutputsOnOnePathAreRefused) {
  TempDir dir;
  auto r = RunTrms(Simulate("--out " + dir.File("same.csv") + " --plot " + dir.File("same.csv")),
                   dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("two outputs cannot share a file"));
  EXPECT_FALSE(fs::exists(dir.File("same.csv")));
  const std::string sc = dir.Write("s.yaml", Scenario("s", 6, 2));
  r = RunTrms(Tune(sc, dir.File("t.yaml"), "--report " + dir.File("t.yaml")), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(dir.File("t.yaml")));
  r = RunTrms("identify --params " + kModel + " --log " + SourcePath("data/logs/train_prbs.csv") +
                  " --out " + dir.File("f.yaml") + " --report " + dir.File("f.yaml"),
              dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(dir.File("f.yaml")));
}

TEST(OutputPolicy, SpecialFilesAreNeverReplaced) {
  TempDir dir;
  ASSERT_EQ(::mkfifo(dir.File("fifo").c_str(), 0644), 0);
  auto r = RunTrms(Simulate("--no-plot --out " + dir.File("fifo")), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("named pipe"));
  struct stat st {};
  ASSERT_EQ(::lstat(dir.File("fifo").c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  r = RunTrms(Simulate("--no-plot --out /dev/null"), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("character device"));
  const std::string in = dir.Write(
      "p.json", R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 2]], "R": [[1]]})");
  r = RunTrms("care --in " + in + " --out " + dir.File("fifo"), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(fs::is_fifo(dir.File("fifo")));
}

TEST(OutputPolicy, MissingOutputFolderIsRefusedBeforeAnyWorkAndNothingIsWritten) {
  TempDir dir;
  const std::string sc = dir.Write("s.yaml", Scenario("s", 6, 2));
  const auto t0 = std::chrono::steady_clock::now();
  auto r = RunTrms(Tune(sc, dir.File("tuned.yaml"), "--report " + dir.File("nodir/r.json"), 1000),
                   dir);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("nodir"));
  EXPECT_FALSE(fs::exists(dir.File("tuned.yaml")));
  EXPECT_LT(s, 5.0);  // refused before 1000 evaluations (minutes), not after
  r = RunTrms(Simulate("--out " + dir.File("x.csv") + " --plot " + dir.File("nodir/x/p.png")), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("nodir/x"));
  EXPECT_THAT(r.err, Not(HasSubstr(".tmp")));
  EXPECT_FALSE(fs::exists(dir.File("x.csv")));
  // A read-only folder (root may write anyway: then only check no crash).
  fs::create_directories(dir.File("ro"));
  ::chmod(dir.File("ro").c_str(), 0555);
  if (::access(dir.File("ro").c_str(), W_OK) != 0) {
    r = RunTrms(Simulate("--no-plot --out " + dir.File("ro/x.csv")), dir);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, HasSubstr("not writable"));
  }
  ::chmod(dir.File("ro").c_str(), 0755);
}

TEST(OutputPolicy, ReplacingAnOutputKeepsItsModeAndFollowsASymlink) {
  TempDir dir;
  ASSERT_EQ(RunTrms(Simulate("--no-plot --out " + dir.File("log.csv")), dir).exit_code, 0);
  ASSERT_EQ(::chmod(dir.File("log.csv").c_str(), 0640), 0);
  fs::create_symlink("log.csv", dir.File("link.csv"));
  const auto r = RunTrms(Simulate("--no-plot --out " + dir.File("link.csv"), 3), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(dir.File("link.csv")));
  struct stat st {};
  ASSERT_EQ(::stat(dir.File("log.csv").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u);
  EXPECT_THAT(Slurp(dir.File("log.csv")), HasSubstr("\n3,"));  // the new 3 s log
  // No temporary file is left behind.
  for (const auto& e : fs::directory_iterator(dir.path())) {
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
}

// --- Output folders -------------------------------------------------------------

TEST(OutputFolder, RerunWithFewerScenariosLeavesNoStaleFiles) {
  TempDir dir;
  const std::string a = dir.Write("a.yaml", Scenario("a", 6, 2));
  const std::string b = dir.Write("b.yaml", Scenario("b", 6, 2));
  auto r = RunTrms(Validate("--scenario " + a + " --scenario " + b, dir.File("out")), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir.File("out/traces_b_rh_lqr.csv")));
  r = RunTrms(Validate("--scenario " + a, dir.File("out")), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir.File("out/traces_a_rh_lqr.csv")));
  EXPECT_FALSE(fs::exists(dir.File("out/traces_b_rh_lqr.csv")));
  // Nothing but the folder and its lock beside the inputs.
  for (const auto& e : fs::directory_iterator(dir.path())) {
    const std::string f = e.path().filename().string();
    EXPECT_TRUE(f == "out" || f == ".out.lock" || f == "a.yaml" || f == "b.yaml") << f;
  }
}

TEST(OutputFolder, SecondConcurrentRunIntoTheSameFolderExitsTwo) {
  TempDir dir;
  const std::string a = dir.Write("a.yaml", Scenario("a", 6, 2));
  ASSERT_EQ(RunTrms(Validate("--scenario " + a, dir.File("out")), dir).exit_code, 0);
  const std::string before = Slurp(dir.File("out/report.json"));
  // Another run holds the folder's lock.
  const int fd = ::open(dir.File(".out.lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const auto r = RunTrms(Validate("--scenario " + a, dir.File("out")), dir);
  ::close(fd);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("another trms run is writing this folder"));
  EXPECT_EQ(Slurp(dir.File("out/report.json")), before);
}

TEST(OutputFolder, KilledRunLeavesThePreviousFolderIntactAndTheNextRunCleansUp) {
  TempDir dir;
  const std::string a = dir.Write("a.yaml", Scenario("a", 6, 2));
  ASSERT_EQ(RunTrms(Validate("--scenario " + a, dir.File("out")), dir).exit_code, 0);
  const std::string before = Slurp(dir.File("out/report.json"));
  // A run of several seconds, terminated after 1 s.
  const std::string slow = dir.Write("slow.yaml", Scenario("slow", 2000, 2));
  const auto r = RunTrms("--version >/dev/null; timeout -s TERM 1 " + std::string(TRMS_BINARY) +
                             " " + Validate("--scenario " + slow, dir.File("out")),
                         dir);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(Slurp(dir.File("out/report.json")), before);
  EXPECT_FALSE(fs::exists(dir.File("out/traces_slow_rh_lqr.csv")));
  ASSERT_EQ(RunTrms(Validate("--scenario " + a, dir.File("out")), dir).exit_code, 0);
  for (const auto& e : fs::directory_iterator(dir.path())) {
    EXPECT_EQ(e.path().filename().string().find(".out.tmp-"), std::string::npos) << e.path();
  }
}

TEST(OutputFolder, AFolderOfOtherFilesOrHoldingAnInputIsNotReplaced) {
  TempDir dir;
  const std::string a = dir.Write("a.yaml", Scenario("a", 6, 2));
  fs::create_directories(dir.File("mine"));
  dir.Write("mine/precious.txt", "keep");
  auto r = RunTrms(Validate("--scenario " + a, dir.File("mine")), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("refusing to replace it"));
  EXPECT_EQ(Slurp(dir.File("mine/precious.txt")), "keep");
  r = RunTrms(Validate("--scenario " + a, dir.path().string()), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("holds the input --scenario"));
  EXPECT_TRUE(fs::exists(a));
  r = RunTrms("pipeline --logs " + dir.path().string() + " --out " + dir.path().string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(fs::exists(a));
}

TEST(OutputFolder, PlotFoldersAndOutputFoldersThatAreFilesOrHoldInputsAreRefused) {
  TempDir dir;
  const std::string log = dir.Write("logs/l.csv", "");
  fs::create_directories(dir.File("logs"));
  ASSERT_EQ(RunTrms(Simulate("--no-plot --out " + dir.File("logs/l.csv")), dir).exit_code, 0);
  const std::string before = Slurp(dir.File("logs/l.csv"));
  // identify --plots into the folder of its log (it writes <log>_fit.csv there).
  auto r = RunTrms("identify --params " + kModel + " --log " + dir.File("logs/l.csv") + " --out " +
                       dir.File("f.yaml") + " --plots " + dir.File("logs"),
                   dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--plots"));
  EXPECT_EQ(Slurp(dir.File("logs/l.csv")), before);
  // validate --out naming a file, or a named pipe.
  const std::string a = dir.Write("a.yaml", Scenario("a", 6, 2));
  r = RunTrms(Validate("--scenario " + a, dir.File("f.txt")), dir);
  EXPECT_EQ(r.exit_code, 0) << "a new folder f.txt is fine: " << r.err;
  dir.Write("plain.txt", "x");
  r = RunTrms(Validate("--scenario " + a, dir.File("plain.txt")), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(Slurp(dir.File("plain.txt")), "x");
  ASSERT_EQ(::mkfifo(dir.File("fifo").c_str(), 0644), 0);
  r = RunTrms(Validate("--scenario " + a, dir.File("fifo")), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(fs::is_fifo(dir.File("fifo")));
  // tune --plots naming a file.
  r = RunTrms(Tune(a, dir.File("t.yaml"), "--plots " + dir.File("plain.txt")), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(dir.File("t.yaml")));
}

// --- Bounds -------------------------------------------------------------------------

TEST(Bounds, CountsThreadsAndSeedsOutsideTheirRangeExitTwoNamingTheFlag) {
  TempDir dir;
  const std::string a = dir.Write("a.yaml", Scenario("a", 6, 2));
  const std::string sc = "--scenario " + a;
  const std::pair<std::string, std::string> cases[] = {
      {Validate(sc, dir.File("o1"), "--monte-carlo 2000000000"), "--monte-carlo 2000000000"},
      {Validate(sc, dir.File("o2"), "--threads -1"), "--threads -1"},
      {Validate(sc, dir.File("o3"), "--seed 18446744073709551616"), "--seed"},
      {Validate(sc, dir.File("o4"), "--seed -1"), "--seed"},
      {Simulate("--seed 18446744073709551616 --no-plot --out " + dir.File("x.csv")), "--seed"},
      {Tune(a, dir.File("t.yaml"), "--seed -1"), "--seed"},
      {Tune(a, dir.File("t.yaml"), "--threads -2"), "--threads"},
      {Pipeline("--monte-carlo -1 --out " + dir.File("p1")), "--monte-carlo -1"},
      {Pipeline("--threads -1 --out " + dir.File("p2")), "--threads -1"},
      {Pipeline("--seed 18446744073709551616 --out " + dir.File("p3")), "--seed"},
      {"identify --params " + kModel + " --log " + SourcePath("data/logs/train_prbs.csv") +
           " --threads -1 --out " + dir.File("f.yaml"),
       "--threads -1"},
      {Simulate("--noise 1e308 --no-plot --out " + dir.File("x.csv")), "--noise"},
  };
  for (const auto& [args, expect] : cases) {
    const auto r = RunTrms(args, dir);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_THAT(r.err, HasSubstr(expect)) << args;
  }
  EXPECT_FALSE(fs::exists(dir.File("x.csv")));
  EXPECT_FALSE(fs::exists(dir.File("t.yaml")));
  EXPECT_FALSE(fs::exists(dir.File("p1")));
}

TEST(Bounds, ThreadsBeyondTheHardwareAreClampedAndSaidSo) {
  TempDir dir;
  const std::string a = dir.Write("a.yaml", Scenario("a", 6, 2));
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = RunTrms(Validate("--scenario " + a, dir.File("o"), "--threads 100000"), dir);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("--threads 100000: this machine has"));
  EXPECT_LT(s, 10.0);
  // identify (3 GB and 13 s with 10 000 threads before) and tune clamp alike.
  const auto id = RunTrms("identify --params " + kModel + " --log " +
                              SourcePath("data/logs/train_prbs.csv") + " --threads 10000 --out " +
                              dir.File("nodir/f.yaml"),
                          dir);
  EXPECT_EQ(id.exit_code, 2);
  EXPECT_THAT(id.err, HasSubstr("--threads 10000: this machine has"));
  const auto tu = RunTrms(Tune(a, dir.File("t.yaml"), "--threads 10000"), dir);
  EXPECT_EQ(tu.exit_code, 0) << tu.err;
  EXPECT_THAT(tu.err, HasSubstr("--threads 10000: this machine has"));
}

TEST(Bounds, TuneEtaOfAHugeBudgetDoesNotOverflow) {
  TempDir dir;
  const std::string a = dir.Write("a.yaml", Scenario("a", 6, 2));
  // An ETA of ~1e16 s (it printed "-35791394:-8"); stopped after 3 s (IPOP
  // restarts keep it running past the first stagnation, ~2 s here).
  // --nominal: one plant per candidate, so that even the sanitizer build
  // prints its first progress line within the 3 s (the robust default
  // scores three plants: it printed none there).
  const auto r = RunTrms("--version >/dev/null; timeout -s TERM 3 " + std::string(TRMS_BINARY) +
                             " tune --model " + kModel + " --controller " + kController +
                             " --scenario " + a +
                             " --nominal --budget 9000000000000000000 --restarts 100 --out " +
                             dir.File("t.yaml"),
                         dir);
  EXPECT_THAT(r.err, HasSubstr("ETA --:--"));
  // Never a negative field, only m:ss, h:mm:ss or "--:--".
  EXPECT_FALSE(std::regex_search(r.err, std::regex(R"((ETA -[0-9])|(:-[0-9]))"))) << r.err;
  EXPECT_FALSE(fs::exists(dir.File("t.yaml")));  // interrupted: nothing written
}

TEST(Bounds, ScenarioStepsAreBoundedNamingTheLimit) {
  TempDir dir;
  const std::string huge = dir.Write("huge.yaml", Scenario("huge", 1e9, 2));
  auto r = RunTrms(Validate("--scenario " + huge, dir.File("o")), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("huge.yaml: duration / delta"));
  EXPECT_THAT(r.err, HasSubstr("limit of 1e+06"));
  EXPECT_THAT(r.err, Not(HasSubstr("bad_alloc")));
  r = RunTrms(Tune(huge, dir.File("t.yaml"), ""), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("limit of 1e+06"));
}

TEST(Bounds, InputsFromDevicesAreReadOnlyUpToTheLimit) {
  TempDir dir;
  auto r = RunTrms("simulate --params /dev/zero --excitation prbs --no-plot --out " +
                       dir.File("x.csv"),
                   dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("/dev/zero: larger than the limit"));
  const std::string sc = dir.Write(
      "z.yaml", "name: z\nduration: 6\nx0: hover\ntransient: 2\n"
                "reference:\n  alpha_v: [{type: csv, file: /dev/zero}]\n"
                "  alpha_h: [{type: constant, value: 0}]\n"
                "disturbance:\n  d_v: [{type: constant, value: 0}]\n"
                "  d_h: [{type: constant, value: 0}]\n");
  r = RunTrms(Validate("--scenario " + sc, dir.File("o")), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("larger than the limit"));
}

TEST(Bounds, DeepNestingInYamlIsRejectedWithoutACrash) {
  TempDir dir;
  const std::string sc = dir.Write(
      "deep.yaml", "name: deep\nduration: " + std::string(100000, '[') + std::string(100000, ']') +
                       "\n");
  const auto r = RunTrms(Validate("--scenario " + sc, dir.File("o")), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("deep.yaml:2: nesting deeper than 64"));
  EXPECT_LT(r.err.size(), 300u);
}

// --- Verdicts that cannot lie ----------------------------------------------------

TEST(Verdicts, ScenarioShorterThanOneControlStepIsBadInput) {
  TempDir dir;
  const std::string tiny = dir.Write("tiny.yaml", Scenario("tiny", 0.001, 0));
  auto r = RunTrms(Validate("--scenario " + tiny, dir.File("o")), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("shorter than one control step"));
  EXPECT_FALSE(fs::exists(dir.File("o")));
  r = RunTrms(Tune(tiny, dir.File("t.yaml"), ""), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(dir.File("t.yaml")));
  // Less than a step after the transient: nothing could be measured.
  const std::string late = dir.Write("late.yaml", Scenario("late", 6, 5.995));
  r = RunTrms(Validate("--scenario " + late, dir.File("o")), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("after the transient"));
}

TEST(Verdicts, TuneWhereEveryRunFailsExitsOneAndWritesNoController) {
  TempDir dir;
  // The pitch torque flips the beam over whatever the weights.
  const std::string flip = dir.Write(
      "flip.yaml",
      "name: flip\nduration: 4\nx0: hover\ntransient: 1\n"
      "reference:\n  alpha_v: [{type: constant, value: 0}]\n  alpha_h: [{type: constant, value: 0}]\n"
      "disturbance:\n  d_v: [{type: step, amplitude: 0.5, time: 0.5}]\n"
      "  d_h: [{type: constant, value: 0}]\n");
  const auto r = RunTrms(Tune(flip, dir.File("t.yaml"), "--report " + dir.File("r.json")), dir);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_THAT(r.err, HasSubstr("failed"));
  EXPECT_FALSE(fs::exists(dir.File("t.yaml")));
  EXPECT_FALSE(fs::exists(dir.File("r.json")));
  EXPECT_THAT(r.out, Not(HasSubstr("rmse after transient alpha_v 0 ")));
}

TEST(Verdicts, BaselineWithoutACareSolutionFailsTheVerdictButTheControllerRuns) {
  TempDir dir;
  std::string base = Slurp(kController);
  const auto q = base.find("Q:"), q_end = base.find('\n', q);
  base.replace(q, q_end - q, "Q:           [1e12, 1e12, 1e12, 1e12, 1e12, 1e12]");
  const auto rr = base.find("R:  "), r_end = base.find('\n', rr);
  base.replace(rr, r_end - rr, "R:           [1e-12, 1e-12]");
  const std::string baseline = dir.Write("baseline.yaml", base);
  const std::string a = dir.Write("a.yaml", Scenario("a", 6, 2));
  const auto r = RunTrms(Validate("--scenario " + a, dir.File("o"), "--baseline " + baseline), dir);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("baseline failed"));
  EXPECT_THAT(r.out, HasSubstr("baseline.yaml"));
  const nlohmann::json j = nlohmann::json::parse(Slurp(dir.File("o/report.json")));
  EXPECT_TRUE(j["baseline_failure"].is_string());
  EXPECT_EQ(j["scenarios"]["a"]["rh_lqr"]["status"], "success");  // the controller ran
  EXPECT_FALSE(j["all_passed"].get<bool>());
}

TEST(Verdicts, TestedLqrWithoutACareSolutionIsAFailureNamingItsFile) {
  TempDir dir;
  std::string c = Slurp(kController);
  c.replace(c.find("type:        rh_lqr"), std::string("type:        rh_lqr").size(),
            "type:        lqr_hover");
  const auto q = c.find("Q:"), q_end = c.find('\n', q);
  c.replace(q, q_end - q, "Q:           [1e12, 1e12, 1e12, 1e12, 1e12, 1e12]");
  const auto rr = c.find("R:  "), r_end = c.find('\n', rr);
  c.replace(rr, r_end - rr, "R:           [1e-12, 1e-12]");
  const std::string ctrl = dir.Write("lqr.yaml", c);
  const std::string a = dir.Write("a.yaml", Scenario("a", 6, 2));
  const auto r = RunTrms("validate --model " + kModel + " --controller " + ctrl + " --scenario " +
                             a + " --out " + dir.File("o") + " --no-plots --quiet",
                         dir);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_THAT(r.err, HasSubstr("lqr.yaml: lqr_hover: no LQR at hover"));
}

// --- Exit codes and messages -----------------------------------------------------

TEST(Messages, OverflowingLogValueIsBadInputNamingFileAndLine) {
  TempDir dir;
  std::string log = "t,tau_m,tau_t,alpha_v,alpha_h\n";
  for (int k = 0; k < 50; ++k) {
    log += std::to_string(0.01 * k) + ",0.01,0,0.1," + (k == 7 ? "1e308" : "0.2") + "\n";
  }
  const std::string path = dir.Write("big.csv", log);
  const auto r = RunTrms("identify --params " + kModel + " --log " + path + " --out " +
                             dir.File("f.yaml"),
                         dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("big.csv:9: column 'alpha_h': value '1e308' exceeds the limit"));
  EXPECT_EQ(trms::testing::CountLines(r.err), 1) << r.err;
}

TEST(Messages, CsvByteOrderMarkIsAcceptedAsInYaml) {
  TempDir dir;
  ASSERT_EQ(RunTrms(Simulate("--no-plot --out " + dir.File("u.csv")), dir).exit_code, 0);
  dir.Write("bom.csv", "\xEF\xBB\xBF" + Slurp(dir.File("u.csv")));
  const auto r = RunTrms("simulate --params " + kModel + " --inputs " + dir.File("bom.csv") +
                             " --no-plot --out " + dir.File("v.csv"),
                         dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST(Messages, InputBytesAreEscapedAndTruncated) {
  TempDir dir;
  const std::string path =
      dir.Write("evil.csv", "t,tau_m,tau_t,\x1b[31mred" + std::string(5000, 'x') + "\n0,0,0,0\n");
  const auto r = RunTrms("simulate --params " + kModel + " --inputs " + path + " --no-plot --out " +
                             dir.File("v.csv"),
                         dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.find('\x1b'), std::string::npos);
  EXPECT_THAT(r.err, HasSubstr("\\x1b[31mred"));
  EXPECT_LT(r.err.size(), 600u);
}

TEST(Messages, IdentifyNamesTheFlagThatWasWrong) {
  TempDir dir;
  const std::string base = "identify --params " + kModel + " --log " +
                           SourcePath("data/logs/train_prbs.csv") + " --out " + dir.File("f.yaml");
  auto r = RunTrms(base + " --channels pitch", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--channels: unknown state column 'pitch'"));
  r = RunTrms(base + " --noise pitch=0.1", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--noise: unknown state column 'pitch'"));
}

TEST(Messages, SecondYamlDocumentIsRejected) {
  TempDir dir;
  const std::string sc = dir.Write("two.yaml", Scenario("two", 6, 2) + "---\na1: -1\n");
  const auto r = RunTrms(Validate("--scenario " + sc, dir.File("o")), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("a second YAML document"));
  const std::string params = dir.Write("p.yaml", Slurp(kModel) + "---\na1: -1\n");
  const auto s = RunTrms("simulate --params " + params + " --excitation prbs --no-plot --out " +
                             dir.File("x.csv"),
                         dir);
  EXPECT_EQ(s.exit_code, 2);
  EXPECT_THAT(s.err, HasSubstr("a second YAML document"));
}

// R = 1e308 is a valid weight, but the default tuning range (3 decades on a
// log scale) leaves double's range: named as such, not "inf is not below inf".
TEST(Messages, TuningRangeBeyondDoubleIsNamed) {
  TempDir dir;
  const std::string a = dir.Write("a.yaml", Scenario("a", 6, 2));
  std::string text = Slurp(kController);
  text.replace(text.find("R:           [10, 10]"), 21, "R: [1e308, 1e308]");
  const std::string c = dir.Write("huge.yaml", text);
  for (const std::string& cmd : {"validate --out " + dir.File("o") + " --no-plots --quiet",
                                 "tune --budget 10 --quiet --out " + dir.File("t.yaml")}) {
    const auto r = RunTrms(cmd + " --model " + kModel + " --controller " + c + " --scenario " + a,
                           dir);
    EXPECT_EQ(r.exit_code, 2) << cmd << r.err;
    EXPECT_THAT(r.err, HasSubstr("huge.yaml")) << cmd;
    EXPECT_THAT(r.err, HasSubstr("R[0]: the range [1e305, 1e311] leaves [1e-300, 1e300]")) << cmd;
    EXPECT_THAT(r.err, ::testing::Not(HasSubstr("inf"))) << cmd;
  }
  EXPECT_FALSE(fs::exists(dir.File("t.yaml")));
}

// yaml-cpp's LoadAll never ends on a stray flow terminator (fuzzing found
// ",1,0,0,0,0],[0,0,1# T\""): every YAML reader must reject it at once.
TEST(Messages, StrayFlowTerminatorInYamlIsRejectedWithoutHanging) {
  TempDir dir;
  const std::string a = dir.Write("a.yaml", Scenario("a", 6, 2));
  const std::string c = dir.Write("stray.yaml", ",1]");
  const auto r = RunTrms("--version >/dev/null; timeout 20 " + std::string(TRMS_BINARY) +
                             " validate --model " + kModel +
                             " --controller " + c + " --scenario " + a + " --out " +
                             dir.File("o") + " --no-plots --quiet; echo rc=$?",
                         dir);
  // Exit 2 (bad input) well within the timeout's 20 s (timeout itself exits 124).
  EXPECT_THAT(r.out, HasSubstr("rc=2")) << r.err;
}

TEST(Messages, ValidateChecksTheTuningSectionAsTuneDoes) {
  TempDir dir;
  const std::string a = dir.Write("a.yaml", Scenario("a", 6, 2));
  const std::string typo = dir.Write("typo.yaml", Slurp(kController) + "tuning:\n  Q_lowr: [1, 1, 1, 1, 1, 1]\n");
  const std::string reversed =
      dir.Write("rev.yaml", Slurp(kController) + "tuning:\n  mu: [0.99, 0.6]\n");
  for (const std::string& c : {typo, reversed}) {
    const auto v = RunTrms("validate --model " + kModel + " --controller " + c + " --scenario " + a +
                               " --out " + dir.File("o") + " --no-plots --quiet",
                           dir);
    const auto t = RunTrms("tune --model " + kModel + " --controller " + c + " --scenario " + a +
                               " --budget 10 --quiet --out " + dir.File("t.yaml"),
                           dir);
    EXPECT_EQ(v.exit_code, 2) << c << v.out;
    EXPECT_EQ(t.exit_code, 2) << c << t.out;
    EXPECT_THAT(v.err, HasSubstr(fs::path(c).filename().string())) << v.err;
    EXPECT_FALSE(fs::exists(dir.File("o")));
  }
}

TEST(Messages, NegativeThresholdIsRejectedNamingFileLineAndKey) {
  TempDir dir;
  const std::string a = dir.Write(
      "neg.yaml", Scenario("neg", 6, 2) + "thresholds:\n  rmse_after_transient: {alpha_v: -0.1}\n");
  const auto r = RunTrms(Validate("--scenario " + a, dir.File("o")), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("neg.yaml:12: thresholds.rmse_after_transient.alpha_v = -0.1: must be >= 0"));
}

TEST(Messages, TimesArePrintedWithSensiblePrecision) {
  TempDir dir;
  // Diverges at a sample time k * delta that is not exact in binary.
  const std::string flip = dir.Write(
      "flip.yaml",
      "name: flip\nduration: 10\nx0: hover\ntransient: 1\n"
      "reference:\n  alpha_v: [{type: constant, value: 0}]\n  alpha_h: [{type: constant, value: 0}]\n"
      "disturbance:\n  d_v: [{type: step, amplitude: 0.5, time: 0.33}]\n"
      "  d_h: [{type: constant, value: 0}]\n");
  const auto r = RunTrms(Validate("--scenario " + flip, dir.File("o")), dir);
  EXPECT_EQ(r.exit_code, 1);
  const std::string report = Slurp(dir.File("o/report.json"));
  const size_t at = report.find("diverged at t = ");
  ASSERT_NE(at, std::string::npos) << report.substr(0, 2000);
  const size_t begin = at + std::string("diverged at t = ").size();
  const std::string t = report.substr(begin, report.find(' ', begin) - begin);
  EXPECT_LE(t.size(), 7u) << t;  // e.g. "1.02", never "1.0200000000000000"
}

}  // namespace
}  // namespace hostile_input_cli_test
}  // namespace trms
