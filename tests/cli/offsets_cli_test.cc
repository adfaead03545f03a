// `trms identify --fit-offsets`: REPORT.json's offsets.<log>.<channel>
// {value, std_error}, the text summary's table and summary line; a channel
// that is not an encoder angle exits 2 naming the flag and writes nothing.
#include <cmath>
#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "trms/log.h"

namespace trms {
namespace offsets_cli_test {
namespace {

using ::testing::HasSubstr;
using trms::testing::RunTrms;
using trms::testing::Slurp;
using trms::testing::SourcePath;
using trms::testing::TempDir;
namespace fs = std::filesystem;

const std::string kTruth = SourcePath("data/params/true_example.yaml");

// A short PRBS log of the example model with `offset` added to alpha_v.
std::string OffsetLog(const TempDir& dir, const std::string& name, int seed, double offset) {
  const std::string raw = dir.File("raw_" + name);
  const auto r = RunTrms("simulate --params " + kTruth + " --no-plot --out " + raw +
                             " --excitation prbs --duration 4 --seed " + std::to_string(seed) +
                             " --noise 0.001",
                         dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  Log log = ReadLog(raw);
  for (StateVector& x : log.x) x(kAlphaV) += offset;
  const std::string out = dir.File(name);
  WriteLog(out, log);
  return out;
}

TEST(OffsetsCli, ReportHasTheOffsetsWithTheirErrors) {
  TempDir dir;
  const std::string a = OffsetLog(dir, "a.csv", 3, 0.05);
  const std::string b = OffsetLog(dir, "b.csv", 4, -0.03);
  const std::string fit = dir.File("fit.yaml"), report = dir.File("report.json");
  const std::string base = "identify --params " + kTruth + " --out " + fit + " --report " + report +
                           " --log " + a + " --log " + b + " --free a1,b1,b2,kfv,Bv --quiet";
  const auto r = RunTrms(base + " --fit-offsets alpha_v", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_THAT(r.out, HasSubstr("2 encoder offsets fitted (2 determined)"));
  EXPECT_THAT(r.out, HasSubstr("| log | channel | offset | std error |"));
  EXPECT_THAT(r.out, HasSubstr("| a.csv | alpha_v |"));
  const nlohmann::json j = nlohmann::json::parse(Slurp(report));
  const double truth[2] = {0.05, -0.03};
  int k = 0;
  for (const char* name : {"a.csv", "b.csv"}) {
    const auto& o = j.at("offsets").at(name).at("alpha_v");
    const double v = o.at("value").get<double>(), se = o.at("std_error").get<double>();
    EXPECT_GT(se, 0);
    EXPECT_LE(std::abs(v - truth[k++]), 3 * se) << name << ": " << v << " +- " << se;
    EXPECT_EQ(o.at("unit"), "rad");
    EXPECT_FALSE(j.at("offsets").at(name).contains("alpha_h"));
  }
  // A held-out log has its own encoder zero: fitted with its x0 on the
  // --x0-window, in the report beside the training logs' (held_out true) and
  // in the table; without it the held-out prediction is worse.
  const std::string v = OffsetLog(dir, "v.csv", 5, 0.04);
  const auto hv = RunTrms(base + " --fit-offsets alpha_v --validate " + v, dir);
  ASSERT_EQ(hv.exit_code, 0) << hv.err << hv.out;
  EXPECT_THAT(hv.out, HasSubstr("| v.csv (held out) | alpha_v |"));
  const nlohmann::json jv = nlohmann::json::parse(Slurp(report));
  const auto& ov = jv.at("offsets").at("v.csv").at("alpha_v");
  EXPECT_TRUE(ov.at("held_out").get<bool>());
  EXPECT_FALSE(jv.at("offsets").at("a.csv").at("alpha_v").at("held_out").get<bool>());
  EXPECT_THAT(ov.at("estimated_on").get<std::string>(), HasSubstr("encoder offsets fitted on the whole log in "));
  // Its std error is conditional on the fitted parameters, whose own errors
  // shift it further (measured: 0.0418 +- 9.5e-05 with a1, b1, b2, kfv, Bv fitted
  // on the two 4 s logs): checked against the encoder zero to 5 mrad.
  const double vv = ov.at("value").get<double>(), vse = ov.at("std_error").get<double>();
  EXPECT_GT(vse, 0);
  EXPECT_NEAR(vv, 0.04, 0.005) << vv << " +- " << vse;
  const double with_offset = jv.at("prediction_fit_percent").at("v.csv").at("alpha_v").get<double>();
  EXPECT_GT(with_offset, 90.0);

  // Without the flag the same logs fail (the constants cannot explain the
  // offsets: measured, residuals > 10 x the noise); the failed report has the
  // key, empty.
  const auto plain = RunTrms(base, dir);
  EXPECT_EQ(plain.exit_code, 1) << plain.err;
  const nlohmann::json jp = nlohmann::json::parse(Slurp(report));
  EXPECT_EQ(jp.at("status"), "failed");
  EXPECT_TRUE(jp.at("offsets").empty());
}

TEST(OffsetsCli, AChannelThatIsNotAnEncoderAngleIsAnError) {
  TempDir dir;
  const std::string a = OffsetLog(dir, "a.csv", 3, 0.05);
  const std::string fit = dir.File("fit.yaml"), report = dir.File("report.json");
  for (const char* bad : {"omega_m", "alpha_v,yaw"}) {
    const auto r = RunTrms("identify --params " + kTruth + " --out " + fit + " --report " + report +
                               " --log " + a + " --fit-offsets " + bad + " --quiet",
                           dir);
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_THAT(r.err, HasSubstr("--fit-offsets"));
    EXPECT_THAT(r.err, HasSubstr(bad));
    EXPECT_FALSE(fs::exists(fit));
    EXPECT_FALSE(fs::exists(report));
  }
}

}  // namespace
}  // namespace offsets_cli_test
}  // namespace trms
