#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli_test_util.h"
#include "trms/log.h"

namespace trms {
namespace simulate_cli_test {
namespace {

using ::testing::HasSubstr;
using trms::testing::CountLines;
using trms::testing::RunTrms;
using trms::testing::SourcePath;
using trms::testing::TempDir;
namespace fs = std::filesystem;

const std::string kTable1 = SourcePath("data/params/table1.yaml");

TEST(SimulateCli, HelpListsEveryCommandAndExitsZero) {
  TempDir dir;
  const auto r = RunTrms("--help", dir);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.out, HasSubstr("simulate"));
  const auto s = RunTrms("simulate --help", dir);
  EXPECT_EQ(s.exit_code, 0);
  for (const char* flag : {"--params", "--inputs", "--excitation", "--duration", "--dt", "--seed",
                           "--x0", "--rtol", "--atol", "--noise", "--columns", "--out"}) {
    EXPECT_THAT(s.out, HasSubstr(flag));
  }
}

TEST(SimulateCli, ExcitationEndToEnd) {
  TempDir dir;
  const std::string out = dir.File("log.csv");
  const auto r = RunTrms("simulate --params " + kTable1 +
                             " --excitation prbs --duration 5 --dt 0.01 --seed 4 --noise 0.001 "
                             "--out " + out,
                         dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Log log = ReadLog(out);
  EXPECT_EQ(log.size(), 501u);
  EXPECT_EQ(log.NumMeasured(), 6);
  EXPECT_NEAR(log.t.back(), 5.0, 1e-12);
  EXPECT_TRUE(fs::exists(dir.File("log.png")));
  EXPECT_GT(fs::file_size(dir.File("log.png")), 10000u);
  // Same seed, same log.
  const auto r2 = RunTrms("simulate --params " + kTable1 +
                              " --excitation prbs --duration 5 --dt 0.01 --seed 4 --noise 0.001 "
                              "--no-plot --out " + dir.File("log2.csv"),
                          dir);
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  EXPECT_EQ(trms::testing::Slurp(out), trms::testing::Slurp(dir.File("log2.csv")));
}

TEST(SimulateCli, InputsFileGivesOneRowPerInputRowAndColumnsSubset) {
  TempDir dir;
  const std::string u = dir.Write("u.csv",
                                  "t,tau_m,tau_t\n0,0.0106,0.0037\n0.5,0.012,0.0037\n"
                                  "1.0,0.0106,0.004\n1.25,0.0106,0.0037\n");
  const std::string out = dir.File("log.csv");
  const auto r = RunTrms("simulate --params " + kTable1 + " --inputs " + u +
                             " --columns alpha_v,alpha_h --no-plot --out " + out,
                         dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Log log = ReadLog(out);
  ASSERT_EQ(log.size(), 4u);
  EXPECT_DOUBLE_EQ(log.t[3], 1.25);
  EXPECT_EQ(log.NumMeasured(), 2);
  EXPECT_TRUE(log.measured[kAlphaV] && log.measured[kAlphaH]);
  EXPECT_DOUBLE_EQ(log.u[1](kTauM), 0.012);
}

// Bad flags and files: non-zero exit, one clear line on stderr, no output.
struct BadCase {
  std::string args;
  std::string message;
};

TEST(SimulateCli, BadInputExitsNonZeroWithOneLineAndNoOutput) {
  TempDir dir;
  const std::string bad_params = dir.Write("bad.yaml", "a1: -1\n");
  const std::string ragged = dir.Write("u.csv", "t,tau_m,tau_t\n0,0.01\n");
  const std::string out = dir.File("out.csv");
  const std::vector<BadCase> cases = {
      {"simulate --params " + kTable1 + " --out " + out, "--inputs FILE or --excitation"},
      {"simulate --params " + kTable1 + " --excitation sawtooth --out " + out, "sawtooth"},
      {"simulate --params /nonexistent.yaml --excitation prbs --out " + out, "/nonexistent.yaml"},
      {"simulate --params " + bad_params + " --excitation prbs --out " + out, "a1"},
      {"simulate --params " + kTable1 + " --inputs " + ragged + " --out " + out, "ragged"},
      {"simulate --params " + kTable1 + " --excitation prbs --x0 1,2,3 --out " + out, "--x0"},
      {"simulate --params " + kTable1 + " --excitation prbs --rtol -1 --out " + out, "rtol"},
      {"simulate --params " + kTable1 + " --excitation prbs --columns pitch --out " + out, "pitch"},
      {"simulate --params " + kTable1 + " --excitation prbs --noise -1 --out " + out, "--noise"},
      {"simulate --params " + kTable1 + " --excitation prbs --duration 0 --out " + out,
       "duration"},
      {"simulate --params " + kTable1 + " --excitation prbs --out /nonexistent/dir/out.csv",
       "/nonexistent/dir/out.csv"},
      {"simulate --params " + kTable1 + " --excitation prbs --bogus --out " + out, "bogus"},
      {"simulate --excitation prbs --out " + out, "--params"},
  };
  for (const auto& c : cases) {
    const auto r = RunTrms(c.args, dir);
    EXPECT_NE(r.exit_code, 0) << c.args;
    EXPECT_EQ(r.exit_code, 2) << c.args;
    EXPECT_THAT(r.err, HasSubstr(c.message)) << c.args;
    EXPECT_LE(CountLines(r.err), 2) << c.args << "\n" << r.err;  // CLI11 adds a "Run with --help" line
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
}

}  // namespace
}  // namespace simulate_cli_test
}  // namespace trms
