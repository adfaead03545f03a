// Voltage-input models through the CLI (issue 12, part 1): simulate writes
// u_m,u_t logs, validate and tune run a controller in volts, and every place
// where a log or plant meets a model rejects the wrong input kind.
#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "trms/controller_config.h"
#include "trms/log.h"
#include "trms/parameters.h"

namespace trms {
namespace voltage_cli_test {
namespace {

using ::testing::HasSubstr;
using trms::testing::CountLines;
using trms::testing::RunTrms;
using trms::testing::Slurp;
using trms::testing::SourcePath;
using trms::testing::TempDir;
namespace fs = std::filesystem;

const std::string kTable1 = SourcePath("data/params/table1.yaml");
const std::string kVoltage = SourcePath("data/params/voltage_example.yaml");
const std::string kVoltageController = SourcePath("data/controllers/voltage.yaml");
const std::string kDefaultController = SourcePath("data/controllers/default.yaml");

TEST(VoltageCli, SimulateWritesVoltsAndIsTheTorqueExperiment) {
  TempDir dir;
  const std::string common = " --excitation prbs --duration 10 --seed 4 --no-plot --out ";
  const auto v = RunTrms("simulate --params " + kVoltage + common + dir.File("v.csv"), dir);
  ASSERT_EQ(v.exit_code, 0) << v.err;
  const auto t = RunTrms("simulate --params " + kTable1 + common + dir.File("t.csv"), dir);
  ASSERT_EQ(t.exit_code, 0) << t.err;
  const std::string text = Slurp(dir.File("v.csv"));
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "t,u_m,u_t,alpha_v,alpha_h,dalpha_v,dalpha_h,omega_m,omega_t");
  const Log lv = ReadLog(dir.File("v.csv"));
  const Log lt = ReadLog(dir.File("t.csv"));
  ASSERT_EQ(lv.input, InputKind::kVoltage);
  ASSERT_EQ(lv.size(), lt.size());
  const Parameters p = LoadParameters(kVoltage);
  // The default experiment in volts is the torque experiment through the
  // actuator: the same torques (to the log's 11 digits) and the same motion.
  double max_state = 0;
  for (size_t k = 0; k < lv.size(); ++k) {
    EXPECT_LE(std::abs(lv.u[k](0)), 2.0);
    EXPECT_LE(std::abs(lv.u[k](1)), 2.5);
    EXPECT_NEAR(p.kum * lv.u[k](0), lt.u[k](0), 1e-12);
    EXPECT_NEAR(p.kut * lv.u[k](1), lt.u[k](1), 1e-12);
    max_state = std::max(max_state, (lv.x[k] - lt.x[k]).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(max_state, 1e-6);
}

TEST(VoltageCli, SimulateRejectsAnInputFileOfTheOtherKind) {
  TempDir dir;
  const std::string volts = dir.Write("volts.csv", "t,u_m,u_t\n0,0.7,0.9\n0.5,0.8,0.9\n1,0.7,0.9\n");
  const std::string torques =
      dir.Write("torques.csv", "t,tau_m,tau_t\n0,0.0106,0.0037\n0.5,0.012,0.0037\n1,0.0106,0.0037\n");
  const auto a = RunTrms("simulate --params " + kTable1 + " --inputs " + volts + " --no-plot --out " +
                             dir.File("a.csv"),
                         dir);
  EXPECT_EQ(a.exit_code, 2);
  EXPECT_THAT(a.err, HasSubstr(volts));
  EXPECT_THAT(a.err, HasSubstr(kTable1));
  EXPECT_THAT(a.err, HasSubstr("voltage log"));
  EXPECT_EQ(CountLines(a.err), 1) << a.err;
  EXPECT_FALSE(fs::exists(dir.File("a.csv")));
  const auto b = RunTrms("simulate --params " + kVoltage + " --inputs " + torques +
                             " --no-plot --out " + dir.File("b.csv"),
                         dir);
  EXPECT_EQ(b.exit_code, 2);
  EXPECT_THAT(b.err, HasSubstr(torques));
  EXPECT_THAT(b.err, HasSubstr(kVoltage));
  EXPECT_THAT(b.err, HasSubstr("torque log"));
  EXPECT_FALSE(fs::exists(dir.File("b.csv")));
  // The right kind runs: the log has the input file's volts.
  const auto c = RunTrms("simulate --params " + kVoltage + " --inputs " + volts +
                             " --no-plot --out " + dir.File("c.csv"),
                         dir);
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_EQ(ReadLog(dir.File("c.csv")).u[1](0), 0.8);
}

TEST(VoltageCli, IdentifyBadInputNamesTheFileAndTheColumns) {
  TempDir dir;
  const std::string out = dir.File("fit.yaml");
  auto identify = [&](const std::string& params, const std::string& log) {
    return RunTrms("identify --params " + params + " --log " + log + " --out " + out + " --quiet",
                   dir);
  };
  // A voltage log against a torque parameter file, and the reverse.
  const std::string volts = dir.File("volts.csv");
  ASSERT_EQ(RunTrms("simulate --params " + kVoltage +
                        " --excitation prbs --duration 3 --no-plot --out " + volts,
                    dir)
                .exit_code,
            0);
  const auto a = identify(kTable1, volts);
  EXPECT_EQ(a.exit_code, 2);
  EXPECT_THAT(a.err, HasSubstr(volts));
  EXPECT_THAT(a.err, HasSubstr(kTable1));
  EXPECT_THAT(a.err, HasSubstr("input: voltage"));
  EXPECT_EQ(CountLines(a.err), 1) << a.err;
  const std::string torques = SourcePath("data/logs/train_prbs.csv");
  const auto b = identify(kVoltage, torques);
  EXPECT_EQ(b.exit_code, 2);
  EXPECT_THAT(b.err, HasSubstr(torques));
  EXPECT_THAT(b.err, HasSubstr(kVoltage));
  EXPECT_THAT(b.err, HasSubstr("torque log"));
  // Both kinds of input column in one log; no input column.
  const std::string both = dir.Write(
      "both.csv", "t,tau_m,tau_t,u_m,u_t,alpha_v\n0,0.01,0.003,0.7,0.9,0\n1,0.01,0.003,0.7,0.9,0\n");
  const auto c = identify(kTable1, both);
  EXPECT_EQ(c.exit_code, 2);
  EXPECT_THAT(c.err, HasSubstr(both + ":1"));
  EXPECT_THAT(c.err, HasSubstr("tau_m, tau_t, u_m, u_t"));
  const std::string none = dir.Write("none.csv", "t,alpha_v,alpha_h\n0,0,0\n1,0,0\n");
  const auto d = identify(kVoltage, none);
  EXPECT_EQ(d.exit_code, 2);
  EXPECT_THAT(d.err, HasSubstr(none + ":1"));
  EXPECT_THAT(d.err, HasSubstr("no input column"));
  EXPECT_THAT(d.err, HasSubstr("u_m,u_t"));
  // kum free on a torque model.
  const auto e = RunTrms("identify --params " + kTable1 + " --log " + torques +
                             " --free a1,kum --out " + out + " --quiet",
                         dir);
  EXPECT_EQ(e.exit_code, 2);
  EXPECT_THAT(e.err, HasSubstr("kum"));
  EXPECT_THAT(e.err, HasSubstr("input: voltage"));
  EXPECT_FALSE(fs::exists(out));
}

// The rows of a trace file (after the header) as numbers, the events column dropped.
std::vector<std::vector<double>> TraceRows(const std::string& path, std::string* header) {
  std::istringstream in(Slurp(path));
  std::string line;
  std::getline(in, *header);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string field;
    std::vector<double> v;
    for (int c = 0; c < 15 && std::getline(row, field, ','); ++c) v.push_back(std::stod(field));
    rows.push_back(v);
  }
  return rows;
}

// The controller in volts on the voltage example is default.yaml's on Table
// I, input for input (voltage.yaml's header): fig4 passes, the loop applies
// the same torques until round-off is amplified (README "known limits": the
// adaptive loop near a rotor-speed zero crossing), and the baseline's metrics
// agree to round-off.
TEST(VoltageCli, ValidateAVoltageModelWithTheVoltageController) {
  TempDir dir;
  const std::string fig4 = SourcePath("data/scenarios/fig4.yaml");
  const auto v = RunTrms("validate --model " + kVoltage + " --controller " + kVoltageController +
                             " --scenario " + fig4 + " --out " + dir.File("v") +
                             " --no-plots --quiet",
                         dir);
  ASSERT_EQ(v.exit_code, 0) << v.out << v.err;
  EXPECT_THAT(v.out, HasSubstr("verdict: PASS"));
  const auto t = RunTrms("validate --model " + kTable1 + " --controller " + kDefaultController +
                             " --scenario " + fig4 + " --out " + dir.File("t") +
                             " --no-plots --quiet",
                         dir);
  ASSERT_EQ(t.exit_code, 0) << t.out << t.err;
  const nlohmann::json a = nlohmann::json::parse(Slurp(dir.File("v/report.json")));
  const nlohmann::json b = nlohmann::json::parse(Slurp(dir.File("t/report.json")));
  for (const char* ch : {"alpha_v", "alpha_h"}) {
    const double x = a["scenarios"]["fig4"]["lqr_hover"]["rmse_after_transient"][ch];
    const double y = b["scenarios"]["fig4"]["lqr_hover"]["rmse_after_transient"][ch];
    EXPECT_NEAR(x, y, 1e-9 * y) << ch;  // measured: 3e-15, 4e-14
  }
  EXPECT_EQ(a["scenarios"]["fig4"]["rh_lqr"]["passed"], true);
  // The traces name the inputs u_m, u_t; in volts they are the torques of
  // the torque loop divided by the gains. Measured: agreement to 1e-8
  // relative up to t = 11.26 s, where the tail torque (and speed) cross zero
  // and step 6's decisions amplify round-off (x3 per sample).
  std::string hv, ht;
  const auto rv = TraceRows(dir.File("v/traces_fig4_rh_lqr.csv"), &hv);
  const auto rt = TraceRows(dir.File("t/traces_fig4_rh_lqr.csv"), &ht);
  EXPECT_THAT(hv, HasSubstr(",omega_t,u_m,u_t,d_v,"));
  EXPECT_THAT(ht, HasSubstr(",omega_t,tau_m,tau_t,d_v,"));
  ASSERT_EQ(rv.size(), rt.size());
  const Parameters p = LoadParameters(kVoltage);
  double max_um = 0;
  for (size_t k = 0; k < rv.size(); ++k) {
    max_um = std::max(max_um, std::abs(rv[k][9]));
    EXPECT_LE(std::abs(rv[k][10]), 2.5);
    if (rv[k][0] > 11.0) continue;
    EXPECT_NEAR(p.kum * rv[k][9], rt[k][9], 1e-7 * std::abs(rt[k][9]) + 1e-12) << "t " << rv[k][0];
    EXPECT_NEAR(p.kut * rv[k][10], rt[k][10], 1e-7 * std::abs(rt[k][10]) + 1e-12) << "t " << rv[k][0];
  }
  EXPECT_LE(max_um, 2.0);
  EXPECT_GT(max_um, 0.5);  // volts, not torques
  // A torque plant under the voltage controller is refused, naming both files.
  const auto m = RunTrms("validate --model " + kVoltage + " --controller " + kVoltageController +
                             " --plant " + kTable1 + " --scenario " + fig4 + " --out " +
                             dir.File("m") + " --no-plots --quiet",
                         dir);
  EXPECT_EQ(m.exit_code, 2);
  EXPECT_THAT(m.err, HasSubstr(kTable1));
  EXPECT_THAT(m.err, HasSubstr(kVoltage));
  EXPECT_THAT(m.err, HasSubstr("torque-input plant"));
  EXPECT_FALSE(fs::exists(dir.File("m")));
}

TEST(VoltageCli, TuneAVoltageModelKeepsTheBoxInVolts) {
  TempDir dir;
  const std::string sc = dir.Write("short.yaml", trms::testing::kShortScenario);
  auto tune = [&](const std::string& model, const std::string& ctrl, const std::string& name) {
    return RunTrms("tune --model " + model + " --controller " + ctrl + " --scenario " + sc +
                       " --budget 20 --seed 2 --threads 2 --out " + dir.File(name + ".yaml") +
                       " --report " + dir.File(name + ".json") + " --quiet",
                   dir);
  };
  const auto v = tune(kVoltage, kVoltageController, "v");
  ASSERT_EQ(v.exit_code, 0) << v.out << v.err;
  const auto t = tune(kTable1, kDefaultController, "t");
  ASSERT_EQ(t.exit_code, 0) << t.out << t.err;
  const ControllerConfig c = LoadControllerConfig(dir.File("v.yaml"));
  EXPECT_EQ(c.u_min, InputVector(-2.0, -2.5));
  EXPECT_EQ(c.u_max, InputVector(2.0, 2.5));
  const nlohmann::json a = nlohmann::json::parse(Slurp(dir.File("v.json")));
  const nlohmann::json b = nlohmann::json::parse(Slurp(dir.File("t.json")));
  EXPECT_LE(a["best_cost"].get<double>(), a["start_cost"].get<double>());
  // The start controller in volts is default.yaml's in N m: the same loop up
  // to round-off, which the adaptive loop amplifies where the tail rotor
  // crosses zero speed (README "known limits": 0.02-11 % on fig4-like
  // scenarios). Measured: start costs 0.05184 vs 0.04971 (4.3 %), and the
  // tuned controllers' costs equal to 1e-11.
  EXPECT_NEAR(a["start_cost"].get<double>(), b["start_cost"].get<double>(),
              0.1 * b["start_cost"].get<double>());
  // The tuned file drives the voltage model.
  const auto val = RunTrms("validate --model " + kVoltage + " --controller " + dir.File("v.yaml") +
                               " --scenario " + sc + " --out " + dir.File("val") + " --no-plots --quiet",
                           dir);
  EXPECT_NE(val.exit_code, 2) << val.err;
}

}  // namespace
}  // namespace voltage_cli_test
}  // namespace trms
