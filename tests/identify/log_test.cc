#include "trms/log.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "test_util.h"
#include "trms/errors.h"

namespace trms {
namespace log_test {
namespace {

using ::testing::HasSubstr;
using trms::testing::TempDir;

void ExpectRejected(const std::string& text, const std::vector<std::string>& parts) {
  TempDir dir;
  const std::string path = dir.Write("log.csv", text);
  try {
    ReadLog(path);
    ADD_FAILURE() << "accepted:\n" << text;
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    for (const auto& part : parts) EXPECT_THAT(e.what(), HasSubstr(part));
  }
}

TEST(Log, RoundTripAllColumns) {
  Log log;
  log.measured.fill(true);
  log.has_disturbance = true;
  for (int k = 0; k < 5; ++k) {
    log.t.push_back(0.01 * k);
    log.u.push_back(InputVector(0.01 + k * 1e-4, 0.003));
    StateVector x;
    x << 0.1 * k, -0.2, 0.3, 0.4, 120 + k, 140;
    log.x.push_back(x);
    log.d.push_back(DisturbanceVector(1e-3 * k, -1e-3));
  }
  TempDir dir;
  WriteLog(dir.File("a.csv"), log);
  const Log r = ReadLog(dir.File("a.csv"));
  ASSERT_EQ(r.size(), 5u);
  EXPECT_TRUE(r.has_disturbance);
  EXPECT_EQ(r.NumMeasured(), 6);
  for (int k = 0; k < 5; ++k) {
    EXPECT_DOUBLE_EQ(r.t[k], log.t[k]);
    EXPECT_LT((r.x[k] - log.x[k]).norm(), 1e-10);
    EXPECT_LT((r.u[k] - log.u[k]).norm(), 1e-12);
    EXPECT_LT((r.d[k] - log.d[k]).norm(), 1e-12);
  }
}

TEST(Log, AnyColumnOrderAndSubsetOfStates) {
  TempDir dir;
  const std::string path = dir.Write("a.csv",
                                     "# a rig that measures only the angles\n"
                                     "alpha_h,tau_t,t,alpha_v,tau_m\n"
                                     "0.5,0.003,0,0.1,0.01\n"
                                     "0.6,0.004,0.01,0.2,0.02\n");
  const Log log = ReadLog(path);
  ASSERT_EQ(log.size(), 2u);
  EXPECT_TRUE(log.measured[kAlphaV]);
  EXPECT_TRUE(log.measured[kAlphaH]);
  EXPECT_FALSE(log.measured[kOmegaM]);
  EXPECT_EQ(log.NumMeasured(), 2);
  EXPECT_DOUBLE_EQ(log.x[1](kAlphaV), 0.2);
  EXPECT_DOUBLE_EQ(log.x[1](kAlphaH), 0.6);
  EXPECT_DOUBLE_EQ(log.u[1](kTauM), 0.02);
  EXPECT_DOUBLE_EQ(log.u[1](kTauT), 0.004);
  EXPECT_DOUBLE_EQ(log.t[1], 0.01);
}

TEST(Log, RejectsNanAndInf) {
  ExpectRejected("t,tau_m,tau_t,alpha_v\n0,0,0,0\n0.01,0,0,nan\n", {":3", "alpha_v", "not finite"});
  ExpectRejected("t,tau_m,tau_t,alpha_v\n0,0,inf,0\n0.01,0,0,0\n", {":2", "tau_t", "not finite"});
}

TEST(Log, RejectsNonNumeric) {
  ExpectRejected("t,tau_m,tau_t,alpha_v\n0,0,0,0\n0.01,x,0,0\n", {":3", "tau_m", "'x'"});
}

TEST(Log, RejectsNonIncreasingTime) {
  ExpectRejected("t,tau_m,tau_t,alpha_v\n0,0,0,0\n0.01,0,0,0\n0.01,0,0,0\n",
                 {":4", "not after", "increase"});
  ExpectRejected("t,tau_m,tau_t,alpha_v\n0.02,0,0,0\n0.01,0,0,0\n", {":3"});
}

TEST(Log, RejectsMissingRequiredColumns) {
  ExpectRejected("t,tau_m,alpha_v\n0,0,0\n0.01,0,0\n", {":1", "missing required columns: tau_t"});
  ExpectRejected("tau_m,tau_t,alpha_v\n0,0,0\n0.01,0,0\n", {"missing required columns: t"});
}

TEST(Log, RejectsRaggedRows) {
  ExpectRejected("t,tau_m,tau_t,alpha_v\n0,0,0,0\n0.01,0,0\n", {":3", "ragged", "3 fields", "4"});
  ExpectRejected("t,tau_m,tau_t,alpha_v\n0,0,0,0,1\n", {":2", "ragged"});
}

TEST(Log, RejectsUnknownDuplicateAndMissingStateColumns) {
  ExpectRejected("t,tau_m,tau_t,alpha_x\n0,0,0,0\n", {":1", "unknown column 'alpha_x'"});
  ExpectRejected("t,tau_m,tau_t,alpha_v,alpha_v\n0,0,0,0,0\n", {"duplicate column 'alpha_v'"});
  ExpectRejected("t,tau_m,tau_t\n0,0,0\n0.1,0,0\n", {"no state column"});
  ExpectRejected("t,tau_m,tau_t,alpha_v,d_v\n0,0,0,0,0\n", {"d_v and d_h"});
}

TEST(Log, RejectsEmptyAndTooShort) {
  ExpectRejected("", {"empty file"});
  ExpectRejected("# only a comment\n", {"empty file"});
  ExpectRejected("t,tau_m,tau_t,alpha_v\n0,0,0,0\n", {"1 data rows", "at least 2"});
}

TEST(Log, InputFilesNeedNoState) {
  TempDir dir;
  LogReadOptions ro;
  ro.require_state = false;
  const Log log = ReadLog(dir.Write("u.csv", "t,tau_m,tau_t\n0,0.01,0.003\n0.5,0.012,0.003\n"), ro);
  EXPECT_EQ(log.NumMeasured(), 0);
  EXPECT_EQ(log.size(), 2u);
}

TEST(Log, ParseStateColumns) {
  const auto c = ParseStateColumns("alpha_v,omega_t");
  EXPECT_TRUE(c[kAlphaV]);
  EXPECT_TRUE(c[kOmegaT]);
  EXPECT_FALSE(c[kAlphaH]);
  EXPECT_THROW(ParseStateColumns("alpha_v,pitch"), InputError);
}

}  // namespace
}  // namespace log_test
}  // namespace trms
