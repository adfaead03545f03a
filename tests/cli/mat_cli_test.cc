// MATLAB .mat logs on the command line (simulate --out/--inputs, identify
// --log, --map) and `trms validate --recorded` (the sim-to-real gap).
#include <matio.h>

#include <cmath>
#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "trms/closed_loop.h"
#include "trms/controller.h"
#include "trms/controller_config.h"
#include "trms/mat_log.h"
#include "trms/parameters.h"
#include "trms/scenario.h"
#include "trms/tracking_validation.h"

namespace trms {
namespace mat_cli_test {
namespace {

using ::testing::HasSubstr;
using trms::testing::RunTrms;
using trms::testing::Slurp;
using trms::testing::SourcePath;
using trms::testing::TempDir;
namespace fs = std::filesystem;

const std::string kModel = trms::testing::Table1Path();
const std::string kController = trms::testing::DefaultControllerPath();

std::string Simulate(const std::string& out, const std::string& extra = "") {
  return "simulate --params " + kModel + " --excitation multisine --duration 10 --no-plot --out " +
         out + " " + extra;
}

TEST(MatCli, SimulateToMatThenIdentifyFromIt) {
  TempDir dir;
  for (const char* version : {"5", "7.3"}) {
    SCOPED_TRACE(version);
    const std::string mat = dir.File(std::string("run") + (version[0] == '5' ? "5" : "73") + ".mat");
    const auto s = RunTrms(Simulate(mat, std::string("--mat-version ") + version), dir);
    ASSERT_EQ(s.exit_code, 0) << s.err;
    EXPECT_THAT(s.out, HasSubstr("(MAT v" + std::string(version) + ")"));
    const Log log = ReadMatLog(mat, {});
    EXPECT_EQ(log.origin.version, version);
    EXPECT_EQ(log.size(), 1001u);
    const std::string report = dir.File("r.json");
    const auto r = RunTrms("identify --params " + kModel + " --log " + mat +
                               " --free a1,b1 --quiet --out " + dir.File("fit.yaml") +
                               " --report " + report,
                           dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.out, HasSubstr("read " + mat + " (MAT v" + version + "): t=t, tau_m=tau_m"));
    const auto j = nlohmann::json::parse(Slurp(report));
    const auto& origin = j["logs"][fs::path(mat).filename().string()]["origin"];
    EXPECT_EQ(origin["format"], "mat");
    EXPECT_EQ(origin["version"], version);
    EXPECT_EQ(origin["variables"]["alpha_v"], "alpha_v");
    // The log is the model's own: the fit stays at the model's constants.
    const Parameters fit = LoadParameters(dir.File("fit.yaml"));
    const Parameters model = LoadParameters(kModel);
    EXPECT_NEAR(fit.a1, model.a1, 1e-6 * std::fabs(model.a1));
  }
}

// A Simulink-style input file: one matrix simin = [t tau_m tau_t].
TEST(MatCli, SimulateInputsFromAMatrixWithMap) {
  TempDir dir;
  const std::string csv = dir.File("run.csv");
  ASSERT_EQ(RunTrms(Simulate(csv), dir).exit_code, 0);
  const Log ref = ReadLog(csv);
  const size_t n = ref.size();
  std::vector<double> simin(3 * n);
  for (size_t k = 0; k < n; ++k) {
    simin[k] = ref.t[k];
    simin[n + k] = ref.u[k](0);
    simin[2 * n + k] = ref.u[k](1);
  }
  const std::string in = dir.File("in.mat");
  {
    mat_t* mat = Mat_CreateVer(in.c_str(), nullptr, MAT_FT_MAT5);
    ASSERT_NE(mat, nullptr);
    size_t dims[2] = {n, 3};
    matvar_t* v = Mat_VarCreate("simin", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, simin.data(), 0);
    ASSERT_EQ(Mat_VarWrite(mat, v, MAT_COMPRESSION_ZLIB), 0);
    Mat_VarFree(v);
    Mat_Close(mat);
  }
  const std::string out = dir.File("out.csv");
  const auto r = RunTrms("simulate --params " + kModel + " --inputs " + in +
                             " --map t=simin:1,tau_m=simin:2,tau_t=simin:3 --no-plot --out " + out,
                         dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("t=simin:1, tau_m=simin:2, tau_t=simin:3, 1001 rows"));
  // The same inputs as the CSV's (to its 11 digits): the same states.
  const Log back = ReadLog(out);
  ASSERT_EQ(back.size(), n);
  for (size_t k = 0; k < n; k += 100) {
    EXPECT_NEAR(back.x[k](0), ref.x[k](0), 1e-9);
    EXPECT_NEAR(back.x[k](1), ref.x[k](1), 1e-9);
  }
  // Without --map: no variable named like a column; the error lists simin.
  const auto bad = RunTrms("simulate --params " + kModel + " --inputs " + in +
                               " --no-plot --out " + dir.File("o2.csv"),
                           dir);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr(in + ": no variables named like log columns"));
  EXPECT_THAT(bad.err, HasSubstr("--map"));
  EXPECT_THAT(bad.err, HasSubstr("simin (1001x3 double)"));
  const auto range = RunTrms("simulate --params " + kModel + " --inputs " + in +
                                 " --map t=simin:1,tau_m=simin:2,tau_t=simin:4 --no-plot --out " +
                                 dir.File("o3.csv"),
                             dir);
  EXPECT_EQ(range.exit_code, 2);
  EXPECT_THAT(range.err,
              HasSubstr("variable 'simin:4' (column 'tau_t'): column 4 out of range"));
  EXPECT_FALSE(fs::exists(dir.File("o2.csv")));
  EXPECT_FALSE(fs::exists(dir.File("o3.csv")));
}

// ----- validate --recorded ---------------------------------------------------

const char* const kShort =
    "name: short\nduration: 12\nx0: hover\ntransient: 4\n"
    "reference:\n  alpha_v: [{type: sine, amplitude: 0.2, period: 20}]\n"
    "  alpha_h: [{type: sine, amplitude: 0.5, period: 30}]\n"
    "disturbance:\n  d_v: [{type: sine, amplitude: 0.004, period: 7}]\n"
    "  d_h: [{type: sine, amplitude: 0.002, period: 11, phase: 1}]\n"
    "thresholds:\n  rmse_after_transient: {alpha_v: 0.05, alpha_h: 0.1}\n"
    "  rescales: {total: 1000000}\n";

// The controller of kController on `plant`, run on the scenario and written
// as a log (what the rig would record): t, the inputs, all states.
Log RecordRun(const std::string& scenario_path, const Parameters& plant, RunSummary* summary) {
  const Scenario s = LoadScenario(scenario_path);
  const ControllerConfig config = LoadControllerConfig(kController);
  const auto controller = MakeController(config, LoadParameters(kModel));
  const ClosedLoopResult r = RunClosedLoop(s, plant, *controller);
  EXPECT_TRUE(r.ok()) << r.message;
  *summary = SummarizeRun(s, config, r);
  Log log;
  log.input = r.input;
  log.measured.fill(true);
  log.t = r.t;
  log.u = r.u;
  log.x = r.x;
  return log;
}

std::string ValidateRecorded(const std::string& scenario, const std::string& recorded,
                             const std::string& out) {
  return "validate --model " + kModel + " --controller " + kController + " --scenario " +
         scenario + " --recorded " + recorded + " --out " + out + " --no-plots --quiet";
}

TEST(ValidateRecordedCli, TheClosedLoopsOwnRunHasNoGap) {
  TempDir dir;
  const std::string sc = dir.Write("short.yaml", kShort);
  RunSummary direct;
  const Log log = RecordRun(sc, LoadParameters(kModel), &direct);
  const std::string mat = dir.File("rig.mat");
  WriteMatLog(mat, log);
  const auto r = RunTrms(ValidateRecorded(sc, mat, dir.File("out")), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_THAT(r.out, HasSubstr("recorded run " + mat + " (1201 rows): pass"));
  const auto j = nlohmann::json::parse(Slurp(dir.File("out/report.json")));
  const auto& rec = j["recorded"];
  EXPECT_EQ(rec["origin"]["format"], "mat");
  EXPECT_EQ(rec["rows"], 1201);
  EXPECT_EQ(rec["passed"], true);
  EXPECT_THAT(rec["unchecked_thresholds"][0].get<std::string>(),
              HasSubstr("rescales.total <= "));
  EXPECT_THAT(rec["unchecked_thresholds"][0].get<std::string>(), HasSubstr("(not in a log)"));
  int compared = 0;
  for (const auto& [metric, chans] : rec["gap"].items()) {
    for (const auto& [ch, gap] : chans.items()) {
      ASSERT_TRUE(gap.is_number()) << metric << "." << ch;
      const double sim = rec["simulated"][metric][ch];
      EXPECT_LE(std::fabs(gap.get<double>()), 1e-12 * std::max(1.0, std::fabs(sim)))
          << metric << "." << ch;
      EXPECT_EQ(sim, j["scenarios"]["short"]["rh_lqr"][metric][ch]) << metric << "." << ch;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 28);  // (5 error x 2 + 2 input x 2) x 2 windows
  EXPECT_TRUE(fs::exists(dir.File("out/traces_short_recorded.csv")));
  EXPECT_THAT(Slurp(dir.File("out/report.md")), HasSubstr("## Recorded run: short"));
}

// The "rig" is another plant (true_example.yaml): the gap is what the log's
// metrics differ from the prediction's.
TEST(ValidateRecordedCli, APerturbedPlantShowsAGap) {
  TempDir dir;
  const std::string sc = dir.Write("short.yaml", kShort);
  RunSummary rig;
  const Log log = RecordRun(sc, LoadParameters(SourcePath("data/params/true_example.yaml")), &rig);
  const std::string csv = dir.File("rig.csv");
  WriteLog(csv, log);
  const auto r = RunTrms(ValidateRecorded(sc, csv, dir.File("out")), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const auto j = nlohmann::json::parse(Slurp(dir.File("out/report.json")));
  const auto& rec = j["recorded"];
  for (const char* ch : {"alpha_v", "alpha_h"}) {
    const double recorded = rec["metrics"]["rmse_after_transient"][ch];
    const double simulated = rec["simulated"]["rmse_after_transient"][ch];
    const double gap = rec["gap"]["rmse_after_transient"][ch];
    // The log's metric is the run's own (the CSV's 12 digits aside) ...
    EXPECT_NEAR(recorded, *MetricValue(rig, "rmse_after_transient", ch), 1e-9 * recorded) << ch;
    // ... the gap its difference from the prediction, and a real one.
    EXPECT_DOUBLE_EQ(gap, recorded - simulated) << ch;
    EXPECT_GT(std::fabs(gap), 0.05 * simulated) << ch << ": recorded " << recorded
                                                << ", simulated " << simulated;
  }
}

TEST(ValidateRecordedCli, BadRecordedRunsAreClearErrors) {
  TempDir dir;
  const std::string sc = dir.Write("short.yaml", kShort);
  // No angle columns: a log of the rotor speeds only.
  const std::string rotors = dir.Write("rotors.csv", "t,tau_m,tau_t,omega_m\n0,0,0,0\n0.01,0,0,0\n");
  auto r = RunTrms(ValidateRecorded(sc, rotors, dir.File("o1")), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr(rotors + ": no alpha_v and alpha_h column"));
  // Times beyond the scenario's 12 s.
  const std::string late = dir.Write("late.csv", "t,tau_m,tau_t,alpha_v,alpha_h\n0,0,0,0,0\n20,0,0,0,0\n");
  r = RunTrms(ValidateRecorded(sc, late, dir.File("o2")), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr(late + ": times 0 .. 20 s leave scenario 'short'"));
  // Two scenarios for one recorded run.
  r = RunTrms(ValidateRecorded(sc, late, dir.File("o3")) + " --scenario " +
                  SourcePath("data/scenarios/fig4.yaml"),
              dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--recorded: a recorded run is a run of one scenario"));
  // --map belongs to --recorded.
  r = RunTrms("validate --model " + kModel + " --controller " + kController + " --scenario " + sc +
                  " --map t=tout --out " + dir.File("o4"),
              dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--map: only with --recorded"));
  for (const char* o : {"o1", "o2", "o3", "o4"}) EXPECT_FALSE(fs::exists(dir.File(o))) << o;
}

}  // namespace
}  // namespace mat_cli_test
}  // namespace trms
