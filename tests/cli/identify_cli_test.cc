// `trms identify` as a user runs it: the success path writes FIT.yaml,
// REPORT.json (with the keys issue 3 fixes) and the plots; bad input exits
// non-zero and leaves no output that looks like a fit.
#include <cmath>
#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../identify/closed_loop_log.h"
#include "cli_test_util.h"
#include "trms/log.h"
#include "trms/parameters.h"
#include "trms/plot.h"

namespace trms {
namespace identify_cli_test {
namespace {

using ::testing::HasSubstr;
using trms::testing::RunTrms;
using trms::testing::Slurp;
using trms::testing::SourcePath;
using trms::testing::TempDir;
namespace fs = std::filesystem;

const std::string kTable1 = SourcePath("data/params/table1.yaml");
const std::string kTruth = SourcePath("data/params/true_example.yaml");

// A short experiment simulated from the example's true parameters.
std::string Simulate(const TempDir& dir, const std::string& name, const std::string& args) {
  const std::string out = dir.File(name);
  const auto r = RunTrms("simulate --params " + kTruth + " --no-plot --out " + out + " " + args, dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return out;
}

class IdentifyCli : public ::testing::Test {
 protected:
  void SetUp() override {
    log_ = Simulate(dir_, "tiny.csv", "--excitation prbs --duration 8 --seed 2 --noise 0.001");
    held_ = Simulate(dir_, "held.csv", "--excitation multisine --duration 8 --seed 1 --noise 0.001");
    fit_ = dir_.File("fit.yaml");
    report_ = dir_.File("report.json");
  }
  // Runs identify; asserts neither output exists unless the run succeeded.
  trms::testing::CliResult Run(const std::string& args) {
    return RunTrms("identify --params " + kTable1 + " --out " + fit_ + " --report " + report_ +
                       " " + args,
                   dir_);
  }
  TempDir dir_;
  std::string log_, held_, fit_, report_;
};

TEST_F(IdentifyCli, HelpListsTheFlags) {
  const auto r = RunTrms("identify --help", dir_);
  EXPECT_EQ(r.exit_code, 0);
  for (const char* flag : {"--params", "--log", "--validate", "--free", "--fix", "--segment",
                           "--threads", "--out", "--report", "--plots", "--substeps", "--loss",
                           "--max-iterations", "--auto-fix", "--noise", "--bound",
                           "--prediction-horizon", "--residual-lags", "--quantization"}) {
    EXPECT_THAT(r.out, HasSubstr(flag));
  }
}

TEST_F(IdentifyCli, TinyLogWritesFitReportAndPlots) {
  const std::string plots = dir_.File("plots");
  const auto r = Run("--log " + log_ + " --validate " + held_ + " --threads 2 --plots " + plots);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  // Progress: one condensed line per iteration on stderr; the table on stdout.
  EXPECT_THAT(r.err, HasSubstr("identify: iter   1"));
  EXPECT_THAT(r.out, HasSubstr("95% interval"));

  // FIT.yaml: the schema of table1.yaml (LoadParameters reads it back).
  ASSERT_TRUE(fs::exists(fit_));
  const Parameters fitted = LoadParameters(fit_);

  // REPORT.json with the required keys.
  ASSERT_TRUE(fs::exists(report_));
  const nlohmann::json j = nlohmann::json::parse(Slurp(report_));
  EXPECT_EQ(j.at("status"), "ok");
  const auto& params = j.at("parameters");
  int free = 0;
  // Every parameter of the fitted (torque-input, symmetric) model, and no
  // structural one it does not have (kum, kut, *_neg).
  for (int i = kFirstStructural; i < kNumParameters; ++i) {
    EXPECT_FALSE(params.contains(ParameterTable()[i].name)) << ParameterTable()[i].name;
  }
  for (int i = 0; i < kFirstStructural; ++i) {
    const ParameterInfo& info = ParameterTable()[i];
    const auto& p = params.at(info.name);
    for (const char* key : {"estimate", "std_error", "ci95", "free"}) {
      EXPECT_TRUE(p.contains(key)) << info.name << "." << key;
    }
    EXPECT_DOUBLE_EQ(p.at("estimate").get<double>(), fitted[ParameterIndexOf(info.name)]);
    if (!p.at("free").get<bool>()) continue;
    ++free;
    if (p.at("identifiable").get<bool>()) {
      ASSERT_TRUE(p.at("std_error").is_number()) << info.name;
      ASSERT_EQ(p.at("ci95").size(), 2u);
      EXPECT_LT(p.at("ci95")[0].get<double>(), p.at("estimate").get<double>());
      EXPECT_GT(p.at("ci95")[1].get<double>(), p.at("estimate").get<double>());
    } else {
      EXPECT_TRUE(p.at("std_error").is_null()) << info.name;  // never a confident number
      EXPECT_TRUE(p.at("ci95").is_null());
    }
  }
  EXPECT_EQ(free, 24);
  EXPECT_EQ(j.at("free_parameters").size(), 24u);
  EXPECT_EQ(j.at("covariance").size(), 24u);
  EXPECT_EQ(j.at("covariance")[0].size(), 24u);
  EXPECT_EQ(j.at("correlation").size(), 24u);
  EXPECT_EQ(j.at("singular_values").size(), 24u);
  EXPECT_TRUE(j.at("unidentifiable").is_array());
  for (const char* log : {"tiny.csv", "held.csv"}) {
    for (const char* ch : {"alpha_v", "alpha_h", "omega_m"}) {
      EXPECT_TRUE(j.at("fit_percent").at(log).at(ch).is_number()) << log << " " << ch;
      EXPECT_TRUE(j.at("rmse").at(log).at(ch).is_number()) << log << " " << ch;
    }
  }
  EXPECT_GT(j.at("fit_percent").at("held.csv").at("alpha_v").get<double>(), 90.0);
  // The 1 s prediction beside the free run, keyed the same way; stable
  // open-loop logs: no free run diverges.
  EXPECT_DOUBLE_EQ(j.at("options").at("prediction_horizon_seconds").get<double>(), 1.0);
  for (const char* log : {"tiny.csv", "held.csv"}) {
    EXPECT_FALSE(j.at("free_run").at(log).at("diverged").get<bool>()) << log;
    EXPECT_TRUE(j.at("logs").at(log).at("prediction").at("ok").get<bool>()) << log;
    EXPECT_EQ(j.at("logs").at(log).at("prediction").at("windows").get<int>(), 8) << log;
    for (const char* ch : {"alpha_v", "alpha_h", "omega_m"}) {
      EXPECT_TRUE(j.at("prediction_fit_percent").at(log).at(ch).is_number()) << log << " " << ch;
      EXPECT_TRUE(j.at("prediction_rmse").at(log).at(ch).is_number()) << log << " " << ch;
    }
  }
  EXPECT_GT(j.at("prediction_fit_percent").at("held.csv").at("alpha_v").get<double>(), 95.0);
  // Residual tests on the training log, every fitted channel.
  const auto& rt = j.at("residual_tests").at("tiny.csv");
  EXPECT_EQ(rt.size(), 6u);
  const auto& av = rt.at("alpha_v");
  EXPECT_EQ(av.at("autocorrelation").at("lags").size(), 26u);
  EXPECT_EQ(av.at("cross_correlation").at("tau_m").at("lags").size(), 51u);
  EXPECT_TRUE(av.at("pass").is_boolean());
  EXPECT_NEAR(av.at("band").get<double>() * std::sqrt(av.at("samples").get<double>()), 2.5758,
              1e-3);
  EXPECT_TRUE(j.at("residual_summary").at("missed_channels").is_array());
  EXPECT_THAT(r.out, HasSubstr("1 s prediction:"));
  EXPECT_THAT(r.out, HasSubstr("residual tests"));
  const auto& solver = j.at("solver");
  EXPECT_GT(solver.at("iterations").get<int>(), 0);
  EXPECT_EQ(solver.at("termination"), "CONVERGENCE");
  EXPECT_EQ(solver.at("recentring"), "none");  // a --init params start is kept
  EXPECT_EQ(solver.at("recentring_iterations"), 0);
  for (const char* key : {"seconds", "initial_cost", "final_cost"}) {
    EXPECT_TRUE(solver.at(key).is_number()) << key;
  }
  EXPECT_LT(solver.at("final_cost").get<double>(), solver.at("initial_cost").get<double>());
  EXPECT_EQ(j.at("logs").at("held.csv").at("role"), "validate");
  if (GnuplotAvailable()) {
    EXPECT_TRUE(fs::exists(plots + "/tiny_fit.png"));
    EXPECT_TRUE(fs::exists(plots + "/held_fit.png"));
    EXPECT_TRUE(fs::exists(plots + "/tiny_resid.png"));
    EXPECT_THAT(Slurp(plots + "/held_fit.csv"), HasSubstr("alpha_v_pred"));
  }
}

// "--noise SIGMA" applies to the channels the logs have (here the angles).
TEST_F(IdentifyCli, ScaledNoiseLevelOnAnAnglesOnlyLog) {
  const std::string angles = Simulate(dir_, "angles.csv",
                                      "--excitation prbs --duration 8 --seed 2 --noise 0.001 "
                                      "--columns alpha_v,alpha_h");
  // Started at the truth with a few parameters free (the others are right).
  const auto r = RunTrms("identify --params " + kTruth + " --out " + fit_ + " --report " + report_ +
                             " --log " + angles + " --noise 0.001 --free a1,b1,b2,kfv,Bv --quiet",
                         dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(Slurp(report_));
  const auto& noise = j.at("logs").at("angles.csv").at("noise_sigma");
  EXPECT_DOUBLE_EQ(noise.at("alpha_v").at("value").get<double>(), 0.001);
  EXPECT_FALSE(noise.at("alpha_v").at("estimated").get<bool>());
  EXPECT_FALSE(noise.contains("omega_m"));
  // A fit at the noise level with white residuals is not repeated with the
  // continuation (IdentifyOptions::loose_continuity_auto).
  EXPECT_FALSE(j.at("solver").at("continuation_retry").at("tried").get<bool>());
  EXPECT_TRUE(j.at("solver").at("continuation_retry").at("stiff_status").is_null());
  EXPECT_DOUBLE_EQ(j.at("options").at("loose_continuity_ratio").get<double>(), 0.0);
  // Encoder steps: the weight combines the noise and the quantisation q / sqrt(12).
  const auto rq = RunTrms("identify --params " + kTruth + " --out " + fit_ + " --report " + report_ +
                              " --log " + angles + " --noise 0.001 --quantization alpha_v=0.00307"
                              " --free a1,b1,b2,kfv,Bv --quiet",
                          dir_);
  ASSERT_EQ(rq.exit_code, 0) << rq.err;
  const nlohmann::json jq = nlohmann::json::parse(Slurp(report_));
  EXPECT_DOUBLE_EQ(jq.at("options").at("quantization").at("alpha_v").get<double>(), 0.00307);
  EXPECT_DOUBLE_EQ(
      jq.at("logs").at("angles.csv").at("noise_sigma").at("alpha_v").at("value").get<double>(),
      std::sqrt(0.001 * 0.001 + 0.00307 * 0.00307 / 12));
  EXPECT_DOUBLE_EQ(
      jq.at("logs").at("angles.csv").at("noise_sigma").at("alpha_h").at("value").get<double>(), 0.001);
  // A per-channel level for a channel no log has is an error.
  fs::remove(fit_);
  fs::remove(report_);
  const auto bad = Run("--log " + angles + " --noise omega_m=0.1");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("omega_m"));
  EXPECT_FALSE(fs::exists(fit_));
}

// Every bad input: an error exit and neither FIT.yaml nor REPORT.json.
TEST_F(IdentifyCli, BadInputExitsTwoAndWritesNothing) {
  const std::string constant = dir_.Write("const_inputs.csv",
                                          "t,tau_m,tau_t\n0,0.012,0.004\n10,0.012,0.004\n");
  // Constant inputs at a fixed state: no excitation at all.
  std::string flat_log;
  {
    std::string csv = "t,tau_m,tau_t,alpha_v,alpha_h\n";
    for (int k = 0; k <= 500; ++k) {
      csv += std::to_string(0.01 * k) + ",0.012,0.004,0.01,-0.2\n";
    }
    flat_log = dir_.Write("flat.csv", csv);
  }
  const std::string rotors =
      Simulate(dir_, "rotors.csv", "--excitation prbs --duration 8 --seed 3 --columns omega_m,omega_t");
  const struct {
    std::string args, message;
  } cases[] = {
      {"--log " + log_ + " --segment 20", "shorter than one shooting segment"},
      {"--log " + flat_log, "no input excitation"},
      {"--log " + rotors, "missing in every log"},
      {"--log " + log_ + " --channels alpha_v,alpha_h,dalpha_v --validate " + rotors,
       "none of the fitted channels"},
      {"--log " + log_ + " --bound a1=0.04:0.05", "outside its bounds"},
      {"--log " + log_ + " --fix a1,nope", "unknown parameter 'nope'"},
      {"--log " + log_ + " --free a1 --fix b1", ""},  // mutually exclusive (usage error)
      {"--log " + dir_.File("missing.csv"), "missing.csv"},
      {"--log " + constant, "no state column"},
      {"--log " + log_ + " --noise omega_q=1", "unknown state column"},
      {"--log " + log_ + " --loss tukey", "unknown loss"},
      {"--log " + log_ + " --prediction-horizon 0", "--prediction-horizon"},
      {"--log " + log_ + " --residual-lags 0", "--residual-lags"},
      {"--log " + log_ + " --quantization alpha_v=-1", "STEP must be > 0"},
      {"--log " + log_ + " --quantization alpha_q=0.003", "unknown state column"},
  };
  for (const auto& c : cases) {
    const auto r = Run(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    if (!c.message.empty()) {
      EXPECT_THAT(r.err, HasSubstr(c.message)) << c.args;
    }
    EXPECT_FALSE(fs::exists(fit_)) << c.args;
    EXPECT_FALSE(fs::exists(report_)) << c.args;
  }
}

// Closed-loop logs of an open-loop-unstable beam: the held-out free run
// diverges and is reported as such (exit 0, no fit %), with the 1 s prediction.
TEST_F(IdentifyCli, DivergedFreeRunIsReportedWithTheTimeAndNoFitPercent) {
  const Parameters rig = trms::testing::UnstableRig();
  const std::string params = dir_.File("rig.yaml");
  SaveParameters(params, rig, {"unstable test rig"});
  const std::string all = "alpha_v,alpha_h,dalpha_v,dalpha_h,omega_m,omega_t";
  const std::string train = dir_.File("cl_prbs.csv"), held = dir_.File("cl_chirp.csv");
  WriteLog(train, trms::testing::ClosedLoopLog(rig, ExcitationType::kPrbs, 1, 20.0, 0.001, all));
  WriteLog(held, trms::testing::ClosedLoopLog(rig, ExcitationType::kChirp, 3, 30.0, 0.001, all));
  const std::string plots = dir_.File("plots");
  const auto r = RunTrms("identify --params " + params + " --out " + fit_ + " --report " + report_ +
                             " --log " + train + " --validate " + held +
                             " --free a1,b1,b2,kfv,Bv --threads 2 --quiet --plots " + plots,
                         dir_);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("DIVERGED at t = "));
  const nlohmann::json j = nlohmann::json::parse(Slurp(report_));
  const auto& fr = j.at("free_run").at("cl_chirp.csv");
  EXPECT_TRUE(fr.at("diverged").get<bool>());
  EXPECT_GT(fr.at("at_s").get<double>(), 0.0);
  EXPECT_LE(fr.at("at_s").get<double>(), 30.0);
  EXPECT_TRUE(fr.at("reason").is_string());
  EXPECT_FALSE(j.at("fit_percent").contains("cl_chirp.csv"));  // never a fit % for it
  EXPECT_FALSE(j.at("rmse").contains("cl_chirp.csv"));
  EXPECT_GE(j.at("prediction_fit_percent").at("cl_chirp.csv").at("alpha_v").get<double>(), 95.0);
  if (GnuplotAvailable()) {
    EXPECT_TRUE(fs::exists(plots + "/cl_chirp_fit.png"));
  }
}

// A fit that stops at the iteration limit: exit 1, no FIT.yaml, and a report
// that says it failed.
TEST_F(IdentifyCli, IterationLimitIsAFailureWithoutFitFile) {
  const auto r = Run("--log " + log_ + " --max-iterations 2");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("iteration limit"));
  EXPECT_FALSE(fs::exists(fit_));
  ASSERT_TRUE(fs::exists(report_));
  const nlohmann::json j = nlohmann::json::parse(Slurp(report_));
  EXPECT_EQ(j.at("status"), "failed");
  EXPECT_EQ(j.at("fit_status"), "iteration_limit");
  EXPECT_TRUE(j.at("covariance").is_null());
  EXPECT_TRUE(j.at("parameters").at("a1").at("std_error").is_null());
}

}  // namespace
}  // namespace identify_cli_test
}  // namespace trms
