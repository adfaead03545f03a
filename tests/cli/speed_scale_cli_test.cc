// `trms identify --fit-speed-scale`: REPORT.json's speed_scale.<channel>
// {value, std, determined, start}, the text summary's table, the fitted
// file's note; bad channels and a channel in no log exit 2 naming the flag
// and the value and write nothing.
#include <cmath>
#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "trms/log.h"

namespace trms {
namespace speed_scale_cli_test {
namespace {

using ::testing::HasSubstr;
using trms::testing::RunTrms;
using trms::testing::Slurp;
using trms::testing::SourcePath;
using trms::testing::TempDir;
namespace fs = std::filesystem;

const std::string kExample = SourcePath("data/params/voltage_example.yaml");

// A short PRBS volts log of the example model, omega_t logged x `factor_t`.
std::string ScaledLog(const TempDir& dir, const std::string& name, int seed, double factor_t,
                      const std::string& columns = "") {
  const std::string raw = dir.File("raw_" + name);
  const auto r = RunTrms("simulate --params " + kExample + " --no-plot --out " + raw +
                             " --excitation prbs --duration 6 --seed " + std::to_string(seed) +
                             " --noise 0.0001" + (columns.empty() ? "" : " --columns " + columns),
                         dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  Log log = ReadLog(raw);
  for (StateVector& x : log.x) x(kOmegaT) *= factor_t;
  const std::string out = dir.File(name);
  WriteLog(out, log);
  return out;
}

TEST(SpeedScaleCli, ReportHasTheScaleWithItsError) {
  TempDir dir;
  const std::string a = ScaledLog(dir, "a.csv", 11, 1.05);
  const std::string b = ScaledLog(dir, "b.csv", 12, 1.05);
  const std::string fit = dir.File("fit.yaml"), report = dir.File("report.json");
  const auto r = RunTrms("identify --params " + kExample + " --out " + fit + " --report " + report +
                             " --log " + a + " --log " + b +
                             " --fit-speed-scale omega_t --threads 2 --quiet",
                         dir);
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_THAT(r.out, HasSubstr("| channel | start | scale | std error |"));
  EXPECT_THAT(r.out, HasSubstr("| omega_t | 1 |"));
  const nlohmann::json j = nlohmann::json::parse(Slurp(report));
  const auto& s = j.at("speed_scale").at("omega_t");
  ASSERT_TRUE(s.at("determined").get<bool>());
  const double v = s.at("value").get<double>(), se = s.at("std").get<double>();
  EXPECT_GT(se, 0);
  EXPECT_LE(std::abs(v - 1 / 1.05), 3 * se) << v << " +- " << se;
  EXPECT_FALSE(j.at("speed_scale").contains("omega_m"));
  EXPECT_THAT(Slurp(fit), HasSubstr("--fit-speed-scale: omega_t [rad/s] = "));
}

TEST(SpeedScaleCli, BadChannelsAreErrorsNamingTheFlag) {
  TempDir dir;
  const std::string a = ScaledLog(dir, "a.csv", 3, 1.0);
  const std::string angles = ScaledLog(dir, "angles.csv", 4, 1.0, "alpha_v,alpha_h");
  const std::string fit = dir.File("fit.yaml"), report = dir.File("report.json");
  for (const char* bad : {"alpha_v", "omega_x", "tau_m", "omega_m,yaw"}) {
    const auto r = RunTrms("identify --params " + kExample + " --out " + fit + " --report " +
                               report + " --log " + a + " --fit-speed-scale " + bad + " --quiet",
                           dir);
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_THAT(r.err, HasSubstr("--fit-speed-scale"));
    EXPECT_THAT(r.err, HasSubstr(bad));
    EXPECT_FALSE(fs::exists(fit));
    EXPECT_FALSE(fs::exists(report));
  }
  const auto r = RunTrms("identify --params " + kExample + " --out " + fit + " --report " + report +
                             " --log " + angles + " --fit-speed-scale omega_m --quiet",
                         dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--fit-speed-scale: channel omega_m is not in any log"));
  EXPECT_FALSE(fs::exists(fit));
  EXPECT_FALSE(fs::exists(report));
}

}  // namespace
}  // namespace speed_scale_cli_test
}  // namespace trms
