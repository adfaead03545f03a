// Issue 12's scenario end to end (README "Fitting your rig's logs"): volts-in
// logs of an open-loop-unstable rig recorded in closed loop (trms simulate
// --closed-loop), encoder-quantised angles with a random zero per log,
// `trms identify --init auto` from a parameter file x/÷100 off the truth in
// every free constant: converges, every determined constant within 3 sigma of
// the truth, the held-out log predicted 1 s ahead at >= 95 % on both angles.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../identify/closed_loop_log.h"
#include "cli_test_util.h"
#include "trms/controller_config.h"
#include "trms/fit.h"
#include "trms/log.h"
#include "trms/parameters.h"

namespace trms {
namespace rig_cli_test {
namespace {

using trms::testing::RunTrms;
using trms::testing::Slurp;
using trms::testing::TempDir;

constexpr double kCount = 2 * M_PI / 2048;  // one encoder count [rad]


TEST(RigCli, ClosedLoopEncoderLogsFitFromFarOffAndPredictTheHeldOutLog) {
#if defined(TRMS_SANITIZED_TESTS)
  GTEST_SKIP() << "three 40 s closed-loop logs and two --init auto fits: Release only";
#endif
  TempDir dir;
  const Parameters truth = testing::WithActuator(testing::UnstableRig(), 0.018, 0.0036);
  SaveParameters(dir.File("truth.yaml"), truth);
  SaveParameters(dir.File("far.yaml"),
                 testing::FarStart(truth, ParameterSpec::Default(truth.structure)));
  // The hover LQR in volts: R = 100 kum^2, 100 kut^2 and the box
  // +-0.03 / kum, +-0.01 / kut V (data/controllers/unstable_lqr.yaml in volts).
  ControllerConfig c = DefaultControllerConfig();
  c.type = ControllerType::kLqrHover;
  c.Q = StateMatrix::Zero();
  c.Q.diagonal() << 1, 0.01, 0.1, 0.001, 1e-6, 1e-6;
  c.R = Eigen::Matrix2d::Zero();
  c.R.diagonal() << 100 * 0.018 * 0.018, 100 * 0.0036 * 0.0036;
  c.u_min = InputVector(-0.03 / 0.018, -0.01 / 0.0036);
  c.u_max = InputVector(0.03 / 0.018, 0.01 / 0.0036);
  SaveControllerConfig(dir.File("lqr_v.yaml"), c);
  struct Run {
    const char* name;
    const char* excitation;
    int seed;
    double zero_v, zero_h;  // the encoders' zero [rad]
  };
  for (const Run& run : {Run{"A.csv", "prbs", 1, 0.037, -0.021}, Run{"B.csv", "multisine", 2, -0.052, 0.013},
                         Run{"V.csv", "prbs", 3, 0.011, 0.044}}) {
    const std::string raw = dir.File(std::string("raw_") + run.name);
    const auto s = RunTrms("simulate --params " + dir.File("truth.yaml") + " --excitation " +
                               run.excitation + " --duration 40 --seed " + std::to_string(run.seed) +
                               " --noise 0.001 --amplitude-m 0.5 --amplitude-t 2.5 --f-max 0.5"
                               " --closed-loop " + dir.File("lqr_v.yaml") +
                               " --hover 0.6,0 --no-plot --out " + raw,
                           dir);
    ASSERT_EQ(s.exit_code, 0) << s.err << s.out;
    Log log = ReadLog(raw);
    for (StateVector& x : log.x) {
      x(kAlphaV) = kCount * std::round((x(kAlphaV) + run.zero_v) / kCount);
      x(kAlphaH) = kCount * std::round((x(kAlphaH) + run.zero_h) / kCount);
    }
    WriteLog(dir.File(run.name), log);
  }
  const std::string report = dir.File("report.json");
  const auto r = RunTrms("identify --params " + dir.File("far.yaml") + " --init auto --log " +
                             dir.File("A.csv") + " --log " + dir.File("B.csv") + " --validate " +
                             dir.File("V.csv") +
                             " --quantization alpha_v=0.00307,alpha_h=0.00307"
                             " --fit-offsets alpha_v,alpha_h --threads 2 --out " +
                             dir.File("fit.yaml") + " --report " + report + " --quiet",
                         dir);
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  std::printf("%s", r.out.substr(0, r.out.find('\n') + 1).c_str());
  const nlohmann::json j = nlohmann::json::parse(Slurp(report));
  EXPECT_EQ(j.at("status"), "ok");
  EXPECT_EQ(j.at("fit_status"), "converged");
  EXPECT_TRUE(j.at("solver").at("anchor_fit").at("ok").get<bool>());
  int determined = 0;
  for (const auto& name : j.at("free_parameters")) {
    const auto& p = j.at("parameters").at(name.get<std::string>());
    if (p.at("std_error").is_null()) continue;
    const int i = ParameterIndexOf(name.get<std::string>());
    const double est = p.at("estimate").get<double>(), se = p.at("std_error").get<double>();
    EXPECT_LE(std::abs(est - truth[i]), 3 * se) << name << ": " << est << " +- " << se << " vs " << truth[i];
    ++determined;
  }
  EXPECT_GE(determined, 20);
  for (const char* ch : {"alpha_v", "alpha_h"}) {
    const double fit = j.at("prediction_fit_percent").at("V.csv").at(ch).get<double>();
    std::printf("held-out 1 s prediction %s %.2f %%\n", ch, fit);
    EXPECT_GE(fit, 95.0) << ch;
  }
}

}  // namespace
}  // namespace rig_cli_test
}  // namespace trms
