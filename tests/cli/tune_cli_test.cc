// `trms tune`: the real binary on a short scenario in temporary folders,
// threaded and over MPI.
#include <cstdlib>
#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"

namespace trms {
namespace tune_cli_test {
namespace {

using ::testing::HasSubstr;
using trms::testing::RunTrms;
using trms::testing::Slurp;
using trms::testing::SourcePath;
using trms::testing::TempDir;
namespace fs = std::filesystem;

const std::string kModel = trms::testing::Table1Path();
const std::string kController = trms::testing::DefaultControllerPath();
const std::string kShort = trms::testing::kShortScenario;

std::string Tune(const std::string& scenario, const std::string& out, const std::string& extra) {
  return "tune --model " + kModel + " --controller " + kController + " --scenario " + scenario +
         " --out " + out + " " + extra;
}

TEST(TuneCli, HelpListsTheFlags) {
  TempDir dir;
  const auto r = RunTrms("tune --help", dir);
  EXPECT_EQ(r.exit_code, 0);
  for (const char* flag : {"--model", "--controller", "--scenario", "--budget", "--time-limit",
                           "--threads", "--seed", "--robust", "--report-from", "--mpi", "--out",
                           "--report", "--plots"}) {
    EXPECT_THAT(r.out, HasSubstr(flag));
  }
}

TEST(TuneCli, ReportProgressAndAControllerValidateAccepts) {
  TempDir dir;
  const std::string sc = dir.Write("short.yaml", kShort);
  const auto r = RunTrms(Tune(sc, dir.File("tuned.yaml"),
                              "--budget 20 --seed 2 --report " + dir.File("TUNE.json")),
                         dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_THAT(r.err, HasSubstr("gen    2  evals    20/20"));  // a progress line per generation
  EXPECT_THAT(r.err, HasSubstr("ETA"));
  const nlohmann::json j = nlohmann::json::parse(Slurp(dir.File("TUNE.json")));
  for (const char* k : {"start_cost", "best_cost", "improvement_percent", "wall_seconds"}) {
    EXPECT_TRUE(j[k].is_number()) << k;
  }
  EXPECT_EQ(j["evaluations"].get<int>(), 20);
  ASSERT_EQ(j["generations"].size(), 2u);
  EXPECT_TRUE(j["generations"][0]["best"].is_number());
  EXPECT_TRUE(j["generations"][0]["median"].is_number());
  EXPECT_LE(j["best_cost"].get<double>(), j["start_cost"].get<double>());
  EXPECT_TRUE(j["metrics"]["start"]["short"]["rmse_after_transient"]["alpha_v"].is_number());
  EXPECT_TRUE(j["metrics"]["tuned"]["short"]["rmse_after_transient"]["alpha_h"].is_number());
  // The tuned file is a controller file validate accepts.
  const auto v = RunTrms("validate --model " + kModel + " --controller " + dir.File("tuned.yaml") +
                             " --scenario " + sc + " --out " + dir.File("val") + " --no-plots",
                         dir);
  EXPECT_NE(v.exit_code, 2) << v.err;
}

// Robust by default: TUNE.json's robustness_check over the nominal plant and
// the two +-15 % corners; --nominal is the search on the nominal plant only,
// without the check (and its own, cheaper, result).
TEST(TuneCli, RobustByDefaultNominalOnRequest) {
  TempDir dir;
  const std::string sc = dir.Write("short.yaml", kShort);
  const auto r = RunTrms(Tune(sc, dir.File("r.yaml"),
                              "--budget 10 --seed 2 --quiet --report " + dir.File("r.json")),
                         dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("robustness check on 3 plants (nominal + 2 perturbed) x 1 scenarios"));
  const nlohmann::json j = nlohmann::json::parse(Slurp(dir.File("r.json")));
  ASSERT_TRUE(j.contains("robustness_check")) << j.dump(1);
  EXPECT_EQ(j["robustness_check"]["plants"],
            nlohmann::json({"nominal", "harder15", "softer15"}));
  EXPECT_EQ(j["robustness_check"]["start_failures"].get<int>(), 0);
  EXPECT_TRUE(j["robustness_check"]["best_regressions"].empty());
  const auto n = RunTrms(Tune(sc, dir.File("n.yaml"),
                              "--budget 10 --seed 2 --quiet --nominal --report " + dir.File("n.json")),
                         dir);
  ASSERT_EQ(n.exit_code, 0) << n.err;
  const nlohmann::json k = nlohmann::json::parse(Slurp(dir.File("n.json")));
  EXPECT_FALSE(k.contains("robustness_check"));
  EXPECT_NE(k["start_cost"].get<double>(), j["start_cost"].get<double>());  // scored otherwise
  // --robust K sets the corner count.
  const auto c = RunTrms(Tune(sc, dir.File("c.yaml"), "--budget 10 --seed 2 --quiet --robust 3"), dir);
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_THAT(c.out, HasSubstr("on 4 plants (nominal + 3 perturbed)"));
  // --nominal --robust K without a report: the old error, naming the flag.
  const auto e = RunTrms(Tune(sc, dir.File("e.yaml"), "--budget 10 --nominal --robust 2"), dir);
  EXPECT_EQ(e.exit_code, 2);
  EXPECT_THAT(e.err, HasSubstr("--report-from"));
  EXPECT_FALSE(fs::exists(dir.File("e.yaml")));
}

TEST(TuneCli, SameSeedSameTunedFileForOneAndTwoThreads) {
  TempDir dir;
  const std::string sc = dir.Write("short.yaml", kShort);
  const auto a = RunTrms(Tune(sc, dir.File("t1.yaml"), "--budget 20 --seed 4 --threads 1 --quiet"), dir);
  const auto b = RunTrms(Tune(sc, dir.File("t2.yaml"), "--budget 20 --seed 4 --threads 2 --quiet"), dir);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(Slurp(dir.File("t1.yaml")), Slurp(dir.File("t2.yaml")));
}

TEST(TuneCli, TwoMpiRanksGiveTheThreadedResult) {
  if (std::string(TRMS_MPIEXEC).empty()) GTEST_SKIP() << "built without MPI";
  TempDir dir;
  const std::string sc = dir.Write("short.yaml", kShort);
  const auto a = RunTrms(Tune(sc, dir.File("threads.yaml"), "--budget 20 --seed 6 --threads 2 --quiet"), dir);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  // OpenMPI refuses root unless told (CI containers run as root); --oversubscribe
  // lets 2 ranks start whatever the slot count of the machine.
  const std::string cmd =
      // OpenMPI itself leaks at exit (ompi_op_base_op_select, MCA components):
      // LeakSanitizer is off for this command only; trms's own code runs under
      // it in the threaded tests.
      "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 "
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 " + std::string(TRMS_MPIEXEC) +
      " --oversubscribe -n 2 " + TRMS_BINARY + " " +
      Tune(sc, dir.File("mpi.yaml"), "--budget 20 --seed 6 --threads 1 --quiet --mpi") + " >" +
      dir.File("mpi.out") + " 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << Slurp(dir.File("mpi.out"));
  EXPECT_EQ(Slurp(dir.File("threads.yaml")), Slurp(dir.File("mpi.yaml")));
}

TEST(TuneCli, BadInputIsAClearErrorAndWritesNothing) {
  TempDir dir;
  const std::string sc = dir.Write("short.yaml", kShort);
  const std::string empty = dir.Write("empty.yaml", "");
  struct Case {
    std::string args, expect;
  };
  const Case cases[] = {
      {"tune --model " + kModel + " --controller " + kController + " --out " + dir.File("o1.yaml"),
       "--scenario"},
      {Tune(sc, dir.File("o2.yaml"), "--budget 0"), "--budget"},
      {Tune(sc, dir.File("o3.yaml"), "--budget 5"), "below one generation"},
      {Tune(sc, dir.File("o4.yaml"), "--mu-range 0.9,0.5"), "mu"},
      {Tune(sc, dir.File("o5.yaml"), "--gamma-range 3,2"), "gamma"},
      {Tune(sc, dir.File("o6.yaml"), "--q-min 1,1,1,1,1,1 --q-max 0.1,1,1,1,1,1"), "Q[0]"},
      {Tune(sc, dir.File("o7.yaml"), "--q-min 1,2"), "--q-min"},
      {Tune(sc, dir.File("o8.yaml"), "--nominal --robust 3"), "--report-from"},  // no corners then
      {Tune(sc, dir.File("o9.yaml"), "--cost ise2"), "--cost"},
      {Tune(dir.File("missing.yaml"), dir.File("o10.yaml"), ""), "missing.yaml"},
      {Tune(empty, dir.File("o11.yaml"), ""), "empty.yaml"},
      {Tune(sc, dir.File("o12.yaml"), "--budget many"), "--budget"},
      {Tune(sc, dir.File("o13.yaml"), "--frobnicate"), "frobnicate"},
  };
  for (const Case& c : cases) {
    const auto r = RunTrms(c.args, dir);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.out << r.err;
    EXPECT_THAT(r.err + r.out, HasSubstr(c.expect)) << c.args;
  }
  for (int i = 1; i <= 13; ++i) EXPECT_FALSE(fs::exists(dir.File("o" + std::to_string(i) + ".yaml")));
}

}  // namespace
}  // namespace tune_cli_test
}  // namespace trms
