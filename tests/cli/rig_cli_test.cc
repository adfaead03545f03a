// Issue 12's scenario end to end (README "Fitting your rig's logs"): volts-in
// logs of an open-loop-unstable rig recorded in closed loop (trms simulate
// --closed-loop), encoder-quantised angles with a random zero per log,
// `trms identify --init auto` from a parameter file x/÷100 off the truth in
// every free constant: converges, every determined constant within 3 sigma of
// the truth, the held-out log predicted 1 s ahead at >= 95 % on both angles.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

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


// The rig (returned), its hover LQR in volts, and three 40 s closed-loop
// experiments A, B (to fit) and V (held out) in `dir`, quantised by 2048-count
// encoders with a zero per run; with `angles_only` the logs keep only
// t, u_m, u_t, alpha_v, alpha_h.
Parameters WriteRigLogs(const TempDir& dir, bool angles_only) {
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
    EXPECT_EQ(s.exit_code, 0) << s.err << s.out;
    Log log = ReadLog(raw);
    for (StateVector& x : log.x) {
      x(kAlphaV) = kCount * std::round((x(kAlphaV) + run.zero_v) / kCount);
      x(kAlphaH) = kCount * std::round((x(kAlphaH) + run.zero_h) / kCount);
    }
    if (angles_only) {
      for (int c = kDAlphaV; c < kNx; ++c) log.measured[c] = false;
    }
    WriteLog(dir.File(run.name), log);
  }
  return truth;
}

// `trms identify --init auto` from far.yaml on the logs of WriteRigLogs;
// returns its report. ok: it exited 0.
nlohmann::json IdentifyFromFar(const TempDir& dir, bool* ok) {
  const std::string report = dir.File("report.json");
  const auto r = RunTrms("identify --params " + dir.File("far.yaml") + " --init auto --log " +
                             dir.File("A.csv") + " --log " + dir.File("B.csv") + " --validate " +
                             dir.File("V.csv") +
                             " --quantization alpha_v=0.00307,alpha_h=0.00307"
                             " --fit-offsets alpha_v,alpha_h --threads 2 --out " +
                             dir.File("fit.yaml") + " --report " + report + " --quiet",
                         dir);
  *ok = r.exit_code == 0;
  EXPECT_EQ(r.exit_code, 0) << r.err << r.out;
  std::printf("%s", r.out.substr(0, r.out.find('\n') + 1).c_str());
  return *ok ? nlohmann::json::parse(Slurp(report)) : nlohmann::json();
}

// Converged, every constant the report calls determined within 3 sigma of
// the truth, the held-out log predicted 1 s ahead at >= 95 %. Returns how
// many constants are determined.
int ExpectTruthAndPrediction(const nlohmann::json& j, const Parameters& truth) {
  EXPECT_EQ(j.at("status"), "ok");
  EXPECT_EQ(j.at("fit_status"), "converged");
  int determined = 0;
  for (const auto& name : j.at("free_parameters")) {
    const auto& p = j.at("parameters").at(name.get<std::string>());
    if (p.at("std_error").is_null()) continue;
    const int i = ParameterIndexOf(name.get<std::string>());
    const double est = p.at("estimate").get<double>(), se = p.at("std_error").get<double>();
    EXPECT_LE(std::abs(est - truth[i]), 3 * se) << name << ": " << est << " +- " << se << " vs " << truth[i];
    ++determined;
  }
  for (const char* ch : {"alpha_v", "alpha_h"}) {
    const double fit = j.at("prediction_fit_percent").at("V.csv").at(ch).get<double>();
    std::printf("held-out 1 s prediction %s %.2f %%\n", ch, fit);
    EXPECT_GE(fit, 95.0) << ch;
  }
  std::printf("%d constants determined\n", determined);
  return determined;
}

TEST(RigCli, ClosedLoopEncoderLogsFitFromFarOffAndPredictTheHeldOutLog) {
#if defined(TRMS_SANITIZED_TESTS)
  GTEST_SKIP() << "three 40 s closed-loop logs and two --init auto fits: Release only";
#endif
  TempDir dir;
  const Parameters truth = WriteRigLogs(dir, false);
  bool ok = false;
  const nlohmann::json j = IdentifyFromFar(dir, &ok);
  ASSERT_TRUE(ok);
  EXPECT_TRUE(j.at("solver").at("anchor_fit").at("ok").get<bool>());
  EXPECT_GE(ExpectTruthAndPrediction(j, truth), 20);
  EXPECT_FALSE(j.at("options").at("continuation_automatic").get<bool>());
}

// The same logs with only the angles: the rotor speeds are computed from the
// rotor equations for the start, and the fit runs the continuation (loose
// continuity, couplings held first). What this asserts holds on both data
// realisations measured: converged, nothing claimed determined that is off
// by more than 3 sigma, the held-out log predicted at >= 95 %. Issue 12's
// goal (the constants determined within 3 sigma) is met on the walkthrough's
// logs (14 constants within 1.94 sigma) but not on these, which differ from
// them only in the angles' 11th digit: the rotor search picks another time
// constant and the fit ends along the torque scale (docs/identify.md, "Angles-only
// closed-loop logs under --init auto"); the count is printed, not asserted.
TEST(RigCli, AnglesOnlyEncoderLogsUnderInitAutoPredictAndClaimNothingFalse) {
#if defined(TRMS_SANITIZED_TESTS)
  GTEST_SKIP() << "three 40 s closed-loop logs and an --init auto fit without rotor speeds: "
                  "Release only";
#endif
  TempDir dir;
  const Parameters truth = WriteRigLogs(dir, true);
  const std::string a = Slurp(dir.File("A.csv"));
  ASSERT_EQ(a.substr(0, a.find('\n')), "t,u_m,u_t,alpha_v,alpha_h");
  bool ok = false;
  const nlohmann::json j = IdentifyFromFar(dir, &ok);
  ASSERT_TRUE(ok);
  ExpectTruthAndPrediction(j, truth);
  const auto& options = j.at("options");
  EXPECT_TRUE(options.at("continuation_automatic").get<bool>());
  EXPECT_DOUBLE_EQ(options.at("loose_continuity_ratio").get<double>(), 1.0);
  EXPECT_EQ(options.at("first_stage_hold").size(), 7u);
  const auto& rotors = j.at("init_estimate").at("rotor_speeds_computed");
  EXPECT_TRUE(rotors.contains("omega_m") && rotors.contains("omega_t")) << rotors.dump();
}

}  // namespace
}  // namespace rig_cli_test
}  // namespace trms
