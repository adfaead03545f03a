#include "trms/parameters.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "test_util.h"
#include "trms/errors.h"
#include "trms/io.h"

namespace trms {
namespace parameters_test {
namespace {

using ::testing::HasSubstr;
using trms::testing::SourcePath;
using trms::testing::TempDir;

std::string Table1Text() {
  std::string s;
  const Parameters p = NominalParameters();
  for (int i = 0; i < kFirstStructural; ++i) {  // Table I's keys (torque input, symmetric)
    s += std::string(ParameterTable()[i].name) + ": " + FormatDouble(p[i]) + "\n";
  }
  return s;
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

// Expects LoadParameters on `text` to throw with every substring in `parts`.
void ExpectRejected(const std::string& text, const std::vector<std::string>& parts) {
  TempDir dir;
  const std::string path = dir.Write("p.yaml", text);
  try {
    LoadParameters(path);
    ADD_FAILURE() << "accepted:\n" << text;
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    for (const auto& part : parts) EXPECT_THAT(e.what(), HasSubstr(part));
  }
}

TEST(Parameters, ShippedTable1IsNominal) {
  const Parameters p = LoadParameters(SourcePath("data/params/table1.yaml"));
  const Parameters n = NominalParameters();
  for (int i = 0; i < kNumParameters; ++i) EXPECT_EQ(p[i], n[i]) << ParameterTable()[i].name;
  EXPECT_TRUE(ValidateParameters(n).empty());
}

TEST(Parameters, EveryParameterHasUnitAndDomain) {
  for (const auto& info : ParameterTable()) {
    EXPECT_GT(std::string(info.unit).size(), 0u) << info.name;
    EXPECT_LE(info.lower, info.nominal) << info.name;
    EXPECT_LE(info.nominal, info.upper) << info.name;
  }
}

TEST(Parameters, SaveLoadRoundTrip) {
  TempDir dir;
  Parameters p = NominalParameters();
  p.a1 = 0.0351234567890123;
  p.ah0 = -0.41;
  SaveParameters(dir.File("out.yaml"), p, {"a header line"});
  const Parameters q = LoadParameters(dir.File("out.yaml"));
  for (int i = 0; i < kNumParameters; ++i) EXPECT_EQ(p[i], q[i]);
}

TEST(Parameters, RejectsUnknownKey) {
  ExpectRejected(Table1Text() + "a8: 1\n", {"unknown key 'a8'", ":30"});
}

TEST(Parameters, ListsAllMissingKeys) {
  std::string t = Table1Text();
  t = Replace(t, "a2: 0.0013\n", "");
  t = Replace(t, "Cc: 0.016\n", "");
  ExpectRejected(t, {"missing keys: a2, Cc"});
}

TEST(Parameters, RejectsNonNumeric) {
  ExpectRejected(Replace(Table1Text(), "b2: 0.2154", "b2: heavy"),
                 {"b2 = 'heavy'", "not a number", ":9"});
}

TEST(Parameters, RejectsNonFinite) {
  ExpectRejected(Replace(Table1Text(), "b2: 0.2154", "b2: .nan"), {"b2", "not finite"});
  ExpectRejected(Replace(Table1Text(), "Bh: 0.1", "Bh: .inf"), {"Bh", "not finite"});
}

TEST(Parameters, RejectsOutOfDomain) {
  ExpectRejected(Replace(Table1Text(), "a1: 0.0347", "a1: -0.0347"),
                 {"a1 = -0.0347", "must be > 0"});
  ExpectRejected(Replace(Table1Text(), "a6: 1.24e-05", "a6: 0"), {"a6 = 0", "must be > 0"});
  ExpectRejected(Replace(Table1Text(), "Bv: 0.006", "Bv: -1e-3"), {"Bv = -0.001", ">= 0"});
}

TEST(Parameters, RejectsMassMatrixNotPositiveDefinite) {
  // a6 > a1 makes M indefinite.
  ExpectRejected(Replace(Table1Text(), "a6: 1.24e-05", "a6: 0.05"), {"not positive definite"});
}

TEST(Parameters, RejectsDuplicateKeyAndSyntaxError) {
  ExpectRejected(Table1Text() + "a1: 0.03\n", {"a1"});
  ExpectRejected("a1: [0.03\n", {"YAML syntax error"});
  ExpectRejected("", {"empty file"});
  ExpectRejected("- 1\n- 2\n", {"expected a map"});
}

TEST(Parameters, MissingFileNamed) {
  try {
    LoadParameters("/nonexistent/p.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/p.yaml"));
  }
}

}  // namespace
}  // namespace parameters_test
}  // namespace trms
