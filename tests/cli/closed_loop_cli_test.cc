// trms simulate --excitation TYPE --closed-loop CTRL.yaml: the experiment
// design for an open-loop-unstable rig (trms/closed_loop_excitation.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "../identify/closed_loop_log.h"
#include "cli_test_util.h"
#include "trms/controller_config.h"
#include "trms/log.h"
#include "trms/parameters.h"

namespace trms {
namespace closed_loop_cli_test {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using trms::testing::DefaultControllerPath;
using trms::testing::RunTrms;
using trms::testing::Slurp;
using trms::testing::Table1Path;
using trms::testing::TempDir;
namespace fs = std::filesystem;

// The unstable rig (hover pitch 0.6 rad) and ClosedLoopLog's LQR as files.
struct RigFiles {
  std::string params, controller;
};
RigFiles WriteRig(const TempDir& dir, double u_max_m = 0.03) {
  const Parameters p = testing::UnstableRig();
  SaveParameters(dir.File("rig.yaml"), p);
  ControllerConfig c = DefaultControllerConfig();
  c.type = ControllerType::kLqrHover;
  c.Q = StateMatrix::Zero();
  c.Q.diagonal() << 1, 0.01, 0.1, 0.001, 1e-6, 1e-6;
  c.R = Eigen::Matrix2d::Identity() * 100;
  c.u_min = InputVector(-0.03, -0.01);
  c.u_max = InputVector(u_max_m, 0.01);
  SaveControllerConfig(dir.File("lqr.yaml"), c);
  return {dir.File("rig.yaml"), dir.File("lqr.yaml")};
}

std::string StateArg(const StateVector& x) {
  std::string s;
  char buf[40];
  for (int i = 0; i < kNx; ++i) {
    std::snprintf(buf, sizeof buf, "%s%.17g", i ? "," : "", x(i));
    s += buf;
  }
  return s;
}

LogReadOptions InputFile() {
  LogReadOptions o;
  o.require_state = false;
  return o;
}

TEST(ClosedLoopCli, KeepsTheUnstableRigAtItsHoverInsideTheBox) {
  TempDir dir;
  const RigFiles rig = WriteRig(dir);
  const auto r = RunTrms("simulate --params " + rig.params + " --excitation prbs --duration 3 " +
                             "--closed-loop " + rig.controller + " --hover 0.6,0 --noise 0.001 " +
                             "--no-plot --out " + dir.File("log.csv"),
                         dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("301 samples"));
  EXPECT_THAT(r.out, HasSubstr("stable"));
  EXPECT_THAT(r.out, HasSubstr(dir.File("log_inputs.csv")));  // the default --inputs-out
  const Log log = ReadLog(dir.File("log.csv"));
  const Log inputs = ReadLog(dir.File("log_inputs.csv"), InputFile());
  ASSERT_EQ(log.size(), 301u);
  ASSERT_EQ(inputs.size(), 301u);
  EXPECT_EQ(inputs.NumMeasured(), 0);
  EXPECT_EQ(Slurp(dir.File("log_inputs.csv")).rfind("t,tau_m,tau_t\n", 0), 0u);
  for (size_t k = 0; k < log.size(); ++k) {
    EXPECT_NEAR(log.x[k](kAlphaV), 0.6, 0.15);
    EXPECT_EQ(inputs.u[k], log.u[k]);
    EXPECT_LE(std::abs(inputs.u[k](0)), 0.03);
    EXPECT_LE(std::abs(inputs.u[k](1)), 0.01);
  }
}

TEST(ClosedLoopCli, TheInputFileReplayedOpenLoopReproducesTheLog) {
  TempDir dir;
  // The shipped stable model and controller: the whole 5 s.
  const auto r = RunTrms("simulate --params " + Table1Path() + " --excitation multisine " +
                             "--duration 5 --closed-loop " + DefaultControllerPath() +
                             " --no-plot --out " + dir.File("cl.csv") + " --inputs-out " +
                             dir.File("play.csv"),
                         dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto replay = RunTrms("simulate --params " + Table1Path() + " --inputs " +
                                  dir.File("play.csv") + " --no-plot --out " + dir.File("re.csv"),
                              dir);
  ASSERT_EQ(replay.exit_code, 0) << replay.err;
  const Log a = ReadLog(dir.File("cl.csv")), b = ReadLog(dir.File("re.csv"));
  ASSERT_EQ(a.size(), 501u);
  ASSERT_EQ(b.size(), a.size());
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_LT((a.x[k] - b.x[k]).head<4>().cwiseAbs().maxCoeff(), 1e-7) << "t = " << a.t[k];
    EXPECT_LT(std::abs(a.x[k](kOmegaM) - b.x[k](kOmegaM)), 1e-4) << "t = " << a.t[k];
  }

  // The unstable rig, from its hover at 0.6 rad: over the first second.
  const RigFiles rig = WriteRig(dir);
  const auto u = RunTrms("simulate --params " + rig.params + " --excitation chirp --duration 1 " +
                             "--closed-loop " + rig.controller + " --hover 0.6,0 --no-plot " +
                             "--out " + dir.File("rig.csv"),
                         dir);
  ASSERT_EQ(u.exit_code, 0) << u.err;
  const StateVector x0 = ComputeEquilibrium(testing::UnstableRig(), 0.6, 0).x;
  const auto ru = RunTrms("simulate --params " + rig.params + " --inputs " +
                              dir.File("rig_inputs.csv") + " --x0 " + StateArg(x0) +
                              " --no-plot --out " + dir.File("rig_re.csv"),
                          dir);
  ASSERT_EQ(ru.exit_code, 0) << ru.err;
  const Log c = ReadLog(dir.File("rig.csv")), d = ReadLog(dir.File("rig_re.csv"));
  ASSERT_EQ(c.size(), 101u);
  ASSERT_EQ(d.size(), c.size());
  for (size_t k = 0; k < c.size(); ++k) {
    EXPECT_LT((c.x[k] - d.x[k]).head<4>().cwiseAbs().maxCoeff(), 1e-6) << "t = " << c.t[k];
  }
}

TEST(ClosedLoopCli, ALoopThatCannotHoldTheBeamExitsOneAndSaysWhen) {
  // The main rotor may add only 2e-5 N m to the hover torque (0.018379 N m):
  // the LQR cannot catch the beam falling, the dither drops it.
  TempDir dir;
  const RigFiles rig = WriteRig(dir, 0.0184);
  const auto r = RunTrms("simulate --params " + rig.params + " --excitation prbs --duration 6 " +
                             "--closed-loop " + rig.controller + " --hover 0.6,0 --no-plot --out " +
                             dir.File("log.csv"),
                         dir);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_THAT(r.out, HasSubstr("DIVERGED at t = "));
  EXPECT_THAT(r.out, HasSubstr("rad from the reference"));
  EXPECT_THAT(r.out, Not(HasSubstr("nan")));
  // The evidence is written: the log shows the fall.
  const Log log = ReadLog(dir.File("log.csv"));
  double worst = 0;
  for (const StateVector& x : log.x) worst = std::max(worst, std::abs(x(kAlphaV) - 0.6));
  EXPECT_GT(worst, 0.5);
  EXPECT_TRUE(fs::exists(dir.File("log_inputs.csv")));
}

TEST(ClosedLoopCli, HelpNamesTheFlagsWithUnits) {
  TempDir dir;
  const auto s = RunTrms("simulate --help", dir);
  ASSERT_EQ(s.exit_code, 0);
  for (const char* text : {"--closed-loop", "--hover", "--inputs-out", "ALPHA_V,ALPHA_H [rad]"}) {
    EXPECT_THAT(s.out, HasSubstr(text));
  }
}

TEST(ClosedLoopCli, BadInputIsAnErrorAndWritesNothing) {
  TempDir dir;
  const std::string base = "simulate --params " + Table1Path() + " --no-plot --out " +
                           dir.File("log.csv") + " ";
  const std::string ctrl = DefaultControllerPath();
  auto expect_error = [&](const std::string& args, const std::string& message) {
    const auto r = RunTrms(base + args, dir);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_THAT(r.err, HasSubstr(message)) << args;
    EXPECT_FALSE(fs::exists(dir.File("log.csv"))) << args;
    EXPECT_FALSE(fs::exists(dir.File("log_inputs.csv"))) << args;
  };
  expect_error("--closed-loop " + ctrl, "--closed-loop needs --excitation");
  const std::string u = dir.Write("u.csv", "t,tau_m,tau_t\n0,0.01,0\n0.01,0.01,0\n");
  expect_error("--closed-loop " + ctrl + " --inputs " + u, "--closed-loop plays a built-in --excitation");
  expect_error("--excitation prbs --closed-loop " + dir.File("missing.yaml"), "missing.yaml");
  expect_error("--excitation prbs --closed-loop " + ctrl + " --hover 0.1", "--hover 0.1: expected");
  expect_error("--excitation prbs --closed-loop " + ctrl + " --hover 1.5,0", "--hover 1.5,0");
  expect_error("--excitation prbs --closed-loop " + ctrl + " --dt 0.02", "--dt 0.02");
  expect_error("--excitation prbs --closed-loop " + ctrl + " --x0 0,0,0,0,0,0", "--x0");
  expect_error("--excitation prbs --hover 0.1,0", "--hover is for --closed-loop");
  // Never clobber an input: the controller file as the input file to play.
  const std::string copy = dir.Write("ctrl.yaml", Slurp(ctrl));
  expect_error("--excitation prbs --closed-loop " + copy + " --inputs-out " + copy, "--inputs-out");
  EXPECT_EQ(Slurp(copy), Slurp(ctrl));
}

TEST(ClosedLoopCli, AMatLogGetsAMatInputFile) {
  TempDir dir;
  const auto r = RunTrms("simulate --params " + Table1Path() + " --excitation step --duration 2 " +
                             "--closed-loop " + DefaultControllerPath() + " --no-plot --out " +
                             dir.File("run.mat"),
                         dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir.File("run.mat")));
  EXPECT_TRUE(fs::exists(dir.File("run_inputs.mat")));
  const auto replay = RunTrms("simulate --params " + Table1Path() + " --inputs " +
                                  dir.File("run_inputs.mat") + " --no-plot --out " +
                                  dir.File("re.csv"),
                              dir);
  EXPECT_EQ(replay.exit_code, 0) << replay.err;
  EXPECT_THAT(replay.err, Not(HasSubstr("error")));
}

}  // namespace
}  // namespace closed_loop_cli_test
}  // namespace trms
