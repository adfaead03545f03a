#include "trms/controller_config.h"

#include <gtest/gtest.h>

#include "test_util.h"
#include "trms/errors.h"

namespace trms {
namespace controller_config_test {
namespace {

using testing::InputErrorOf;
using testing::TempDir;

// A valid file; `replace` swaps one line (by key) for another text.
std::string ValidText(const std::string& key = "", const std::string& line = "") {
  const std::vector<std::pair<std::string, std::string>> lines = {
      {"type", "type: rh_lqr"},
      {"delta", "delta: 0.01"},
      {"Q", "Q: [100, 50, 1, 2, 0.001, 0.002]"},
      {"R", "R: [10, 20]"},
      {"mu", "mu: 0.95"},
      {"gamma", "gamma: 1.5"},
      {"R_min", "R_min: 0.01"},
      {"R_max", "R_max: 1000"},
      {"max_rescale", "max_rescale: 12"},
      {"u_min", "u_min: [-0.03, -0.01]"},
      {"u_max", "u_max: [0.03, 0.01]"},
      {"rcond_min", "rcond_min: 1e-10"},
  };
  std::string text;
  for (const auto& [k, l] : lines) {
    if (k == key) {
      if (!line.empty()) text += line + "\n";
    } else {
      text += l + "\n";
    }
  }
  return text;
}

TEST(ControllerConfig, LoadsEveryKey) {
  TempDir dir;
  const ControllerConfig c = LoadControllerConfig(dir.Write("c.yaml", ValidText()));
  EXPECT_EQ(c.type, ControllerType::kRhLqr);
  EXPECT_EQ(c.delta, 0.01);
  EXPECT_EQ(c.Q(0, 0), 100);
  EXPECT_EQ(c.Q(5, 5), 0.002);
  EXPECT_EQ(c.Q(0, 1), 0);
  EXPECT_EQ(c.R(1, 1), 20);
  EXPECT_EQ(c.mu, 0.95);
  EXPECT_EQ(c.gamma, 1.5);
  EXPECT_EQ(c.R_min, 0.01);
  EXPECT_EQ(c.R_max, 1000);
  EXPECT_EQ(c.max_rescale, 12);
  EXPECT_EQ(c.u_min, InputVector(-0.03, -0.01));
  EXPECT_EQ(c.u_max, InputVector(0.03, 0.01));
  EXPECT_EQ(c.rcond_min, 1e-10);
  std::string why;
  EXPECT_TRUE(c.IsValid(&why)) << why;
}

TEST(ControllerConfig, FullMatricesAndBaselineType) {
  TempDir dir;
  const std::string q =
      "Q:\n  - [2, 1, 0, 0, 0, 0]\n  - [1, 2, 0, 0, 0, 0]\n  - [0, 0, 1, 0, 0, 0]\n"
      "  - [0, 0, 0, 1, 0, 0]\n  - [0, 0, 0, 0, 1, 0]\n  - [0, 0, 0, 0, 0, 1]";
  std::string text = ValidText("Q", q);
  text = text.substr(0, text.find("R: ")) + "R: [[2, 0.5], [0.5, 1]]\n" +
         text.substr(text.find("mu:"));
  text.replace(text.find("rh_lqr"), 6, "lqr_hover");
  const ControllerConfig c = LoadControllerConfig(dir.Write("c.yaml", text));
  EXPECT_EQ(c.type, ControllerType::kLqrHover);
  EXPECT_EQ(c.Q(0, 1), 1);
  EXPECT_EQ(c.Q(1, 0), 1);
  EXPECT_EQ(c.R(0, 1), 0.5);
}

TEST(ControllerConfig, ShippedDefaultLoadsAndEqualsDefaultControllerConfig) {
  const ControllerConfig c = LoadControllerConfig(testing::SourcePath("data/controllers/default.yaml"));
  const ControllerConfig d = DefaultControllerConfig();
  EXPECT_EQ(c.type, d.type);
  EXPECT_EQ(c.delta, d.delta);
  EXPECT_EQ(c.Q, d.Q);
  EXPECT_EQ(c.R, d.R);
  EXPECT_EQ(c.mu, d.mu);
  EXPECT_EQ(c.gamma, d.gamma);
  EXPECT_EQ(c.R_min, d.R_min);
  EXPECT_EQ(c.R_max, d.R_max);
  EXPECT_EQ(c.max_rescale, d.max_rescale);
  EXPECT_EQ(c.u_min, d.u_min);
  EXPECT_EQ(c.u_max, d.u_max);
  EXPECT_EQ(c.rcond_min, d.rcond_min);
  EXPECT_EQ(c.c_hat_filter, d.c_hat_filter);
  EXPECT_EQ(c.reference_mode, d.reference_mode);
  EXPECT_EQ(c.reference_filter, d.reference_filter);
}

TEST(ControllerConfig, ReferenceModeIsOptionalCheckedAndSaved) {
  TempDir dir;
  const std::string base = ValidText("", "");
  // Absent: the paper's algorithm.
  const ControllerConfig a = LoadControllerConfig(dir.Write("a.yaml", base));
  EXPECT_EQ(a.reference_mode, ReferenceMode::kPaper);
  EXPECT_EQ(a.reference_filter, 0.0);
  const ControllerConfig b = LoadControllerConfig(
      dir.Write("b.yaml", base + "reference_mode: trajectory\nreference_filter: 0.25\n"));
  EXPECT_EQ(b.reference_mode, ReferenceMode::kTrajectory);
  EXPECT_EQ(b.reference_filter, 0.25);
  EXPECT_EQ(LoadControllerConfig(dir.Write("p.yaml", base + "reference_mode: paper\n")).reference_mode,
            ReferenceMode::kPaper);
  std::string msg = InputErrorOf(
      [&] { LoadControllerConfig(dir.Write("c.yaml", base + "reference_mode: smooth\n")); });
  EXPECT_NE(msg.find("c.yaml:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("reference_mode = 'smooth'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("paper, trajectory"), std::string::npos) << msg;
  msg = InputErrorOf(
      [&] { LoadControllerConfig(dir.Write("d.yaml", base + "reference_filter: -0.5\n")); });
  EXPECT_NE(msg.find("d.yaml:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("reference_filter = -0.5"), std::string::npos) << msg;
  for (const ReferenceMode m : {ReferenceMode::kPaper, ReferenceMode::kTrajectory}) {
    ControllerConfig c = DefaultControllerConfig();
    c.reference_mode = m;
    c.reference_filter = 0.125;
    SaveControllerConfig(dir.File("s.yaml"), c);
    const ControllerConfig back = LoadControllerConfig(dir.File("s.yaml"));
    EXPECT_EQ(back.reference_mode, m);
    EXPECT_EQ(back.reference_filter, 0.125);
  }
}

TEST(ControllerConfig, CHatFilterIsOptionalCheckedAndSaved) {
  TempDir dir;
  const std::string base = ValidText("", "");
  EXPECT_EQ(LoadControllerConfig(dir.Write("a.yaml", base)).c_hat_filter, 0.0);
  EXPECT_EQ(LoadControllerConfig(dir.Write("b.yaml", base + "c_hat_filter: 0.25\n")).c_hat_filter,
            0.25);
  const std::string msg = InputErrorOf(
      [&] { LoadControllerConfig(dir.Write("c.yaml", base + "c_hat_filter: -1\n")); });
  EXPECT_NE(msg.find("c.yaml:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("c_hat_filter = -1"), std::string::npos) << msg;
  ControllerConfig c = DefaultControllerConfig();
  c.c_hat_filter = 0.3;
  SaveControllerConfig(dir.File("s.yaml"), c);
  EXPECT_EQ(LoadControllerConfig(dir.File("s.yaml")).c_hat_filter, 0.3);
}

TEST(ControllerConfig, SaveRoundTripsExactly) {
  TempDir dir;
  ControllerConfig c = DefaultControllerConfig();
  c.Q(0, 0) = 1.0 / 3.0;
  c.Q(1, 2) = c.Q(2, 1) = 0.1;  // a full matrix
  c.R(0, 0) = 0.1 + 0.2;
  c.type = ControllerType::kLqrHover;
  const std::string p = dir.File("saved.yaml");
  SaveControllerConfig(p, c, {"tuned by a test"});
  const ControllerConfig back = LoadControllerConfig(p);
  EXPECT_EQ(back.type, c.type);
  EXPECT_EQ(back.Q, c.Q);
  EXPECT_EQ(back.R, c.R);
  EXPECT_EQ(back.mu, c.mu);
  EXPECT_EQ(back.max_rescale, c.max_rescale);
  EXPECT_EQ(back.u_min, c.u_min);
  EXPECT_EQ(back.rcond_min, c.rcond_min);
  // Diagonal matrices are written as lists.
  SaveControllerConfig(p, DefaultControllerConfig());
  EXPECT_EQ(LoadControllerConfig(p).Q, DefaultControllerConfig().Q);
}

struct Rejection {
  std::string key, line;     // the replaced line ("" removes it)
  std::string expected;      // a part of the message
};

void PrintTo(const Rejection& r, std::ostream* os) { *os << r.key << " -> '" << r.line << "'"; }

class ControllerConfigRejects : public ::testing::TestWithParam<Rejection> {};

TEST_P(ControllerConfigRejects, WithFileLineKeyAndValue) {
  TempDir dir;
  const Rejection& r = GetParam();
  const std::string path = dir.Write("c.yaml", ValidText(r.key, r.line));
  const std::string msg = InputErrorOf([&] { LoadControllerConfig(path); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find(r.expected), std::string::npos) << "message: " << msg;
}

// Line numbers: the replaced key's line is its index + 1 in ValidText.
INSTANTIATE_TEST_SUITE_P(
    All, ControllerConfigRejects,
    ::testing::Values(
        Rejection{"type", "type: mpc", "c.yaml:1: type = 'mpc': unknown controller type (allowed: rh_lqr, lqr_hover)"},
        Rejection{"delta", "delta: 0", "c.yaml:2: delta = 0: must be > 0"},
        Rejection{"delta", "delta: fast", "c.yaml:2: delta = 'fast': not a number"},
        Rejection{"delta", "delta: nan", "c.yaml:2: delta = 'nan': not finite"},
        Rejection{"Q", "Q: [1, 1, 1, 1, 1]", "c.yaml:3: Q: expected 6 numbers (the diagonal) or a 6x6 matrix"},
        Rejection{"Q", "Q: [1, 1, 1, 1, 1, 0]", "c.yaml:3: Q = [1, 1, 1, 1, 1, 0]: must be symmetric positive definite; it is not positive definite"},
        Rejection{"Q", "Q: [1, 1, 1, -1, 1, 1]", "Q = [1, 1, 1, -1, 1, 1]: must be symmetric positive definite"},
        Rejection{"Q", "Q: [1, 1, x, 1, 1, 1]", "c.yaml:3: Q[2] = 'x': not a number"},
        Rejection{"Q", "Q: [[1, 2, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0], [0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, 0, 0, 0, 1]]",
                  "c.yaml:3: Q = [[1, 2, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0]"},
        Rejection{"Q", "Q: [[1, 2, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0], [0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, 0, 0, 0, 1]]",
                  "it is not symmetric"},
        Rejection{"Q", "Q: [[1, 0], [0, 1], [1], [1], [1], [1]]", "c.yaml:3: Q[0]: expected 6 numbers"},
        Rejection{"R", "R: [1, 0]", "c.yaml:4: R = [1, 0]: must be symmetric positive definite; it is not positive definite (smallest eigenvalue 0)"},
        Rejection{"R", "R: [[1, 2], [2, 1]]", "c.yaml:4: R = [[1, 2], [2, 1]]: must be symmetric positive definite; it is not positive definite (smallest eigenvalue -"},
        Rejection{"R", "R: 1", "c.yaml:4: R: expected 2 numbers (the diagonal) or a 2x2 matrix"},
        Rejection{"mu", "mu: 1", "c.yaml:5: mu = 1: must be in (0, 1)"},
        Rejection{"mu", "mu: 0", "c.yaml:5: mu = 0: must be in (0, 1)"},
        Rejection{"gamma", "gamma: 1", "c.yaml:6: gamma = 1: must be > 1"},
        Rejection{"R_min", "R_min: 0", "c.yaml:7: R_min = 0: must be in (0, 1]"},
        Rejection{"R_min", "R_min: 2", "c.yaml:7: R_min = 2: must be in (0, 1]"},
        Rejection{"R_max", "R_max: 0.5", "c.yaml:8: R_max = 0.5: must be finite and >= 1"},
        Rejection{"max_rescale", "max_rescale: 2.5", "c.yaml:9: max_rescale = 2.5: must be an integer in [0, 1000]"},
        Rejection{"max_rescale", "max_rescale: -1", "c.yaml:9: max_rescale = -1: must be an integer"},
        Rejection{"u_min", "u_min: [0.03, -0.01]", "c.yaml:11: u_min = [0.03, -0.01], u_max = [0.03, 0.01]: needs u_min < u_max for tau_m"},
        Rejection{"u_min", "u_min: [-0.03]", "c.yaml:10: u_min: expected a list of 2 numbers [tau_m, tau_t] in N m"},
        Rejection{"u_max", "u_max: [0.03, -0.02]", "needs u_min < u_max for tau_t"},
        Rejection{"rcond_min", "rcond_min: 1", "c.yaml:12: rcond_min = 1: must be in [0, 1)"},
        Rejection{"rcond_min", "", "c.yaml: missing keys: rcond_min"},
        Rejection{"mu", "", "missing keys: mu"},
        Rejection{"gamma", "gamma: 2\ngain: 3", "c.yaml:7: controller: unknown key 'gain' (allowed: type, delta, Q, R,"},
        Rejection{"gamma", "gamma: 2\ngamma: 3", "c.yaml:7: duplicate key 'gamma'"}));

TEST(ControllerConfig, RejectsBrokenYamlAndNonMaps) {
  TempDir dir;
  const std::string a = dir.Write("a.yaml", "type: [rh_lqr\n");
  EXPECT_NE(InputErrorOf([&] { LoadControllerConfig(a); }).find("YAML syntax error"),
            std::string::npos);
  const std::string b = dir.Write("b.yaml", "- 1\n- 2\n");
  EXPECT_NE(InputErrorOf([&] { LoadControllerConfig(b); }).find("expected a map"), std::string::npos);
  const std::string c = dir.Write("c.yaml", "");
  EXPECT_NE(InputErrorOf([&] { LoadControllerConfig(c); }).find("empty file"), std::string::npos);
  EXPECT_NE(InputErrorOf([&] { LoadControllerConfig(dir.File("none.yaml")); }).find("cannot open"),
            std::string::npos);
}

TEST(ControllerConfig, IsValidNamesTheField) {
  ControllerConfig c = DefaultControllerConfig();
  std::string why;
  c.gamma = 0.5;
  EXPECT_FALSE(c.IsValid(&why));
  EXPECT_NE(why.find("gamma = 0.5"), std::string::npos) << why;
  c = DefaultControllerConfig();
  c.u_max(1) = -0.02;
  EXPECT_FALSE(c.IsValid(&why));
  EXPECT_NE(why.find("tau_t"), std::string::npos) << why;
}

}  // namespace
}  // namespace controller_config_test
}  // namespace trms
