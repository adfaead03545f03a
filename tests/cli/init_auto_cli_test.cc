// `trms identify --init auto` through the CLI (issue 12, part 3): the start
// computed from the logs is recorded in the report; bad values and logs the
// regression cannot use are clear errors naming the flag, file and column.
#include <filesystem>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"

namespace trms {
namespace init_auto_cli_test {
namespace {

using ::testing::HasSubstr;
using trms::testing::CountLines;
using trms::testing::RunTrms;
using trms::testing::Slurp;
using trms::testing::SourcePath;
using trms::testing::TempDir;
namespace fs = std::filesystem;

const std::string kVoltage = SourcePath("data/params/voltage_example.yaml");

TEST(InitAutoCli, ReportRecordsTheComputedStart) {
  TempDir dir;
  const std::string a = dir.File("a.csv"), b = dir.File("b.csv");
  for (const auto& [path, kind, seed] :
       {std::tuple{a, "prbs", "1"}, std::tuple{b, "multisine", "2"}}) {
    ASSERT_EQ(RunTrms("simulate --params " + kVoltage + " --excitation " + kind +
                          " --duration 8 --noise 0.0001 --seed " + seed + " --no-plot --out " + path,
                      dir)
                  .exit_code,
              0);
  }
  const std::string out = dir.File("fit.yaml"), report = dir.File("fit.json");
  const auto r = RunTrms("identify --params " + kVoltage + " --init auto --log " + a + " --log " + b +
                             " --threads 2 --out " + out + " --report " + report + " --quiet",
                         dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(Slurp(report));
  EXPECT_EQ(j["init"], "auto");
  EXPECT_EQ(j["options"]["init"], "auto");
  const nlohmann::json& ie = j["init_estimate"];
  EXPECT_GT(ie["samples"].get<int>(), 0);
  EXPECT_GT(ie["iterations"].get<int>(), 0);
  // Every free constant has its computed start; a fixed one (b2) has none.
  for (const auto& name : j["free_parameters"]) {
    EXPECT_TRUE(ie["start"].contains(name.get<std::string>())) << name;
    EXPECT_TRUE(j["parameters"][name.get<std::string>()].contains("auto_start")) << name;
  }
  EXPECT_FALSE(ie["start"].contains("b2"));
  EXPECT_DOUBLE_EQ(ie["smoothing_seconds"].get<double>(), 0.04);  // the --init-smoothing default
  EXPECT_TRUE(ie["yaw_inertia_split_from_params"].is_boolean());
  // Whether the fit was repeated from its estimate, in the report's words.
  const std::string how = j["solver"]["recentring"];
  EXPECT_TRUE(how == "none" || how == "repeated" || how == "repeat_failed") << how;
  if (how != "repeated") {
    EXPECT_EQ(j["solver"]["recentring_iterations"], 0);
  }
  EXPECT_THAT(Slurp(out), HasSubstr("--init auto"));
  // --init auto runs the continuation by default (--loose-continuity auto:
  // 0.1); 0 turns it off, and the report says which ran.
  EXPECT_DOUBLE_EQ(j["options"]["loose_continuity_ratio"].get<double>(), 0.1);
  EXPECT_THAT(r.out, HasSubstr("continuity loose (0.1 sigma) then 0.01 sigma"));
  const auto off = RunTrms("identify --params " + kVoltage + " --init auto --log " + a +
                               " --log " + b + " --threads 2 --loose-continuity 0 --out " + out +
                               " --report " + report + " --quiet",
                           dir);
  ASSERT_EQ(off.exit_code, 0) << off.err;
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(Slurp(report))["options"]["loose_continuity_ratio"]
                       .get<double>(),
                   0.0);
  EXPECT_THAT(off.out, ::testing::Not(HasSubstr("continuity loose")));
}

TEST(InitAutoCli, BadInitValueAndUnusableLogs) {
  TempDir dir;
  const std::string out = dir.File("fit.yaml");
  const std::string angles = dir.File("angles.csv");
  ASSERT_EQ(RunTrms("simulate --params " + kVoltage +
                        " --excitation prbs --duration 5 --noise 0.001 --columns alpha_v,alpha_h "
                        "--no-plot --out " + angles,
                    dir)
                .exit_code,
            0);
  const auto foo = RunTrms("identify --params " + kVoltage + " --init foo --log " + angles +
                               " --out " + out + " --quiet",
                           dir);
  EXPECT_EQ(foo.exit_code, 2);
  EXPECT_THAT(foo.err, HasSubstr("--init"));
  EXPECT_THAT(foo.err, HasSubstr("'foo'"));
  EXPECT_EQ(CountLines(foo.err), 1) << foo.err;
  const auto a = RunTrms("identify --params " + kVoltage + " --init auto --log " + angles +
                             " --out " + out + " --quiet",
                         dir);
  EXPECT_EQ(a.exit_code, 2);
  EXPECT_THAT(a.err, HasSubstr(angles));
  EXPECT_THAT(a.err, HasSubstr("omega_m"));
  EXPECT_THAT(a.err, HasSubstr("--init"));
  EXPECT_FALSE(fs::exists(out));
  // A smoothing width that is not > 0 names the flag.
  const std::string log = dir.File("full.csv");
  ASSERT_EQ(RunTrms("simulate --params " + kVoltage +
                        " --excitation prbs --duration 5 --noise 0.001 --no-plot --out " + log,
                    dir)
                .exit_code,
            0);
  for (const char* bad : {"0", "-0.1"}) {
    const auto s = RunTrms("identify --params " + kVoltage + " --init auto --init-smoothing " +
                               bad + " --log " + log + " --out " + out + " --quiet",
                           dir);
    EXPECT_EQ(s.exit_code, 2) << bad << ": " << s.err;
    EXPECT_THAT(s.err, HasSubstr("--init-smoothing")) << s.err;
    EXPECT_FALSE(fs::exists(out));
  }
  // So does a continuation ratio outside [0.01, 1] (0 and auto aside).
  for (const char* bad : {"2", "0.001", "-1", "loose"}) {
    const auto s = RunTrms("identify --params " + kVoltage + " --init auto --loose-continuity " +
                               bad + " --log " + log + " --out " + out + " --quiet",
                           dir);
    EXPECT_EQ(s.exit_code, 2) << bad << ": " << s.err;
    EXPECT_THAT(s.err, HasSubstr("--loose-continuity: '" + std::string(bad) + "'")) << s.err;
    EXPECT_EQ(CountLines(s.err), 1) << s.err;
    EXPECT_FALSE(fs::exists(out));
  }
}

}  // namespace
}  // namespace init_auto_cli_test
}  // namespace trms
