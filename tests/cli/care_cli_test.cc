// `trms care`: runs the real binary (TRMS_BINARY) on temporary files.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace care_cli_test {
namespace {

namespace fs = std::filesystem;

class CareCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("trms_care_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  static std::string Read(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  // Runs trms with `args`; returns the exit code, stdout and stderr in out_/err_.
  int Run(const std::string& args) {
    const std::string out = (dir_ / "stdout.txt").string(), err = (dir_ / "stderr.txt").string();
    const std::string cmd = std::string(TRMS_BINARY) + " " + args + " >" + out + " 2>" + err;
    const int status = std::system(cmd.c_str());
    out_ = Read(out);
    err_ = Read(err);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  fs::path dir_;
  std::string out_, err_;
};

// Double integrator, Q = diag(1, 2), R = 1 (CAREX 1): X = [[2, 1], [1, 2]].
const char* const kGood =
    R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 2]], "R": [[1]]})";

TEST_F(CareCli, SolvesAndWritesTheResult) {
  const std::string in = Write("case.json", kGood);
  const std::string out = (dir_ / "x.json").string();
  ASSERT_EQ(Run("care --in " + in + " --out " + out), 0) << err_;
  EXPECT_NE(out_.find("success"), std::string::npos) << out_;
  const nlohmann::json r = nlohmann::json::parse(Read(out));
  EXPECT_EQ(r["status"], "success");
  EXPECT_EQ(r["message"], "");
  ASSERT_EQ(r["X"].size(), 2u);
  const double expected[2][2] = {{2, 1}, {1, 2}};
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) EXPECT_NEAR(r["X"][i][j].get<double>(), expected[i][j], 1e-14);
  }
  ASSERT_EQ(r["K"].size(), 1u);
  EXPECT_NEAR(r["K"][0][0].get<double>(), 1.0, 1e-14);
  EXPECT_NEAR(r["K"][0][1].get<double>(), 2.0, 1e-14);
  EXPECT_LE(r["residual"].get<double>(), 1e-15);
  ASSERT_EQ(r["closed_loop_eigenvalues"].size(), 2u);  // eig [[0 1]; [-1 -2]] = -1, -1
  EXPECT_NEAR(r["closed_loop_eigenvalues"][0][0].get<double>(), -1.0, 1e-7);
}

TEST_F(CareCli, PrintsToStdoutWithoutOut) {
  const std::string in = Write("case.json", kGood);
  ASSERT_EQ(Run("care --in " + in), 0) << err_;
  const nlohmann::json r = nlohmann::json::parse(out_);
  EXPECT_EQ(r["status"], "success");
  EXPECT_NEAR(r["X"][1][1].get<double>(), 2.0, 1e-14);
}

TEST_F(CareCli, NoStabilisingSolutionWritesTheStatusAndExitsOne) {
  // Oscillator with Q = 0: Hamiltonian eigenvalues on the imaginary axis.
  const std::string in = Write(
      "osc.json", R"({"A": [[0, 1], [-1, 0]], "B": [[0], [1]], "Q": [[0, 0], [0, 0]], "R": [[1]]})");
  const std::string out = (dir_ / "x.json").string();
  EXPECT_EQ(Run("care --in " + in + " --out " + out), 1);
  EXPECT_NE(err_.find("no_stabilizing_solution"), std::string::npos) << err_;
  ASSERT_TRUE(fs::exists(out));
  const nlohmann::json r = nlohmann::json::parse(Read(out));
  EXPECT_EQ(r["status"], "no_stabilizing_solution");
  EXPECT_FALSE(r["message"].get<std::string>().empty());
  EXPECT_TRUE(r["X"].empty());
}

TEST_F(CareCli, RNotPositiveDefiniteIsBadInputAndWritesNothing) {
  const std::string in = Write(
      "r.json", R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 2]], "R": [[-1]]})");
  const std::string out = (dir_ / "x.json").string();
  EXPECT_EQ(Run("care --in " + in + " --out " + out), 2);
  EXPECT_NE(err_.find("r_not_positive_definite"), std::string::npos) << err_;
  EXPECT_NE(err_.find(in), std::string::npos) << err_;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CareCli, QNotSymmetricIsBadInput) {
  const std::string in = Write(
      "qs.json", R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0.5], [0, 2]], "R": [[1]]})");
  EXPECT_EQ(Run("care --in " + in), 2);
  EXPECT_NE(err_.find("q_not_symmetric_psd"), std::string::npos) << err_;
}

TEST_F(CareCli, DuplicateKeyIsRejected) {
  const std::string in = Write(
      "dup.json",
      R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 2]], "R": [[1]], "R": [[-1]]})");
  EXPECT_EQ(Run("care --in " + in), 2);
  EXPECT_NE(err_.find("'R' appears twice"), std::string::npos) << err_;
}

TEST_F(CareCli, DeepNestingIsRejectedWithoutACrashOrAHugeMessage) {
  for (int depth : {50000, 100000}) {
    const std::string in = Write("deep.json", "{\"A\": " + std::string(depth, '[') +
                                                  std::string(depth, ']') + "}");
    EXPECT_EQ(Run("care --in " + in), 2) << depth;
    EXPECT_NE(err_.find("nesting deeper than 64"), std::string::npos) << err_.substr(0, 300);
    EXPECT_LT(err_.size(), 400u);
  }
}

TEST_F(CareCli, OutputEqualToInputIsRefused) {
  const std::string text =
      R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 2]], "R": [[1]]})";
  const std::string in = Write("p.json", text);
  EXPECT_EQ(Run("care --in " + in + " --out " + in), 2);
  EXPECT_NE(err_.find("is also the input --in"), std::string::npos) << err_;
  EXPECT_EQ(Read(in), text);
}

TEST_F(CareCli, IndefiniteQIsRejectedUnlessThePsdCheckIsOff) {
  // Q = diag(1, -0.01): symmetric, indefinite. SciPy would solve it.
  const std::string in = Write(
      "q.json",
      R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, -0.01]], "R": [[1]]})");
  EXPECT_EQ(Run("care --in " + in), 2);
  EXPECT_NE(err_.find("q_not_symmetric_psd"), std::string::npos) << err_;
  EXPECT_EQ(Run("care --no-psd-check --in " + in), 0) << err_;
  const nlohmann::json r = nlohmann::json::parse(out_);
  EXPECT_EQ(r["status"], "success");
  // x12 = 1, x22 = sqrt(q2 + 2 x12) = sqrt(1.99), x11 = x12 x22.
  EXPECT_NEAR(r["X"][1][1].get<double>(), std::sqrt(1.99), 1e-14);
  EXPECT_NEAR(r["X"][0][0].get<double>(), std::sqrt(1.99), 1e-14);
}

struct BadCase {
  const char* name;
  const char* json;
  const char* expect;  // must appear in the one-line error
};

TEST_F(CareCli, BadInputIsAnErrorNamingFileAndKeyAndWritesNothing) {
  const BadCase cases[] = {
      {"syntax", R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]] "Q": 1})", "invalid JSON"},
      {"missing", R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 2]]})",
       "missing key 'R'"},
      {"unknown",
       R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 2]], "R": [[1]], "S": 1})",
       "unknown key 'S'"},
      {"ragged", R"({"A": [[0, 1], [0]], "B": [[0], [1]], "Q": [[1, 0], [0, 2]], "R": [[1]]})",
       "key 'A': ragged"},
      {"not_number",
       R"({"A": [[0, 1], [0, "x"]], "B": [[0], [1]], "Q": [[1, 0], [0, 2]], "R": [[1]]})",
       "key 'A': entry [1][1]"},
      {"flat", R"({"A": [0, 1], "B": [[0], [1]], "Q": [[1, 0], [0, 2]], "R": [[1]]})", "key 'A'"},
      {"B_rows",
       R"({"A": [[0, 1], [0, 0]], "B": [[0], [1], [2]], "Q": [[1, 0], [0, 2]], "R": [[1]]})",
       "key 'B'"},
      {"Q_size", R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1]], "R": [[1]]})",
       "key 'Q'"},
      {"R_size",
       R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 2]], "R": [[1, 0], [0, 1]]})",
       "key 'R'"},
      {"A_square", R"({"A": [[0, 1]], "B": [[0]], "Q": [[1]], "R": [[1]]})", "key 'A'"},
      {"array", R"([1, 2])", "expected a JSON object"},
      {"overflow", R"({"A": [[9999e681]], "B": [[1]], "Q": [[1]], "R": [[1]]})", "number overflow"},
  };
  for (const BadCase& c : cases) {
    const std::string in = Write(std::string(c.name) + ".json", c.json);
    const fs::path out = dir_ / (std::string(c.name) + "_x.json");
    EXPECT_EQ(Run("care --in " + in + " --out " + out.string()), 2) << c.name;
    EXPECT_NE(err_.find(in), std::string::npos) << c.name << ": " << err_;
    EXPECT_NE(err_.find(c.expect), std::string::npos) << c.name << ": " << err_;
    EXPECT_EQ(std::count(err_.begin(), err_.end(), '\n'), 1) << c.name << ": one line: " << err_;
    EXPECT_FALSE(fs::exists(out)) << c.name;
  }
  // A missing file and a missing flag.
  EXPECT_EQ(Run("care --in " + (dir_ / "nope.json").string()), 2);
  EXPECT_NE(err_.find("nope.json"), std::string::npos) << err_;
  EXPECT_EQ(Run("care"), 2);
}

}  // namespace
}  // namespace care_cli_test
