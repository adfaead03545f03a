// Tests of QuietSolverLogging (solver_logging.h): Ceres' glog lines below
// FATAL are off in trms's programs unless the user asked for them.
#include <cstdlib>
#include <string>

#include <glog/logging.h>
#include <gtest/gtest.h>

#include "trms/solver_logging.h"

namespace trms {
namespace {

// Restores glog's threshold after a test.
class SolverLogging : public ::testing::Test {
 protected:
  void SetUp() override { saved_ = FLAGS_minloglevel; }
  void TearDown() override { FLAGS_minloglevel = saved_; }
  int saved_ = 0;
};

TEST_F(SolverLogging, CeresErrorLinesAreOff) {
  if (std::getenv("GLOG_minloglevel") != nullptr) GTEST_SKIP() << "GLOG_minloglevel is set";
  FLAGS_minloglevel = google::GLOG_INFO;
  QuietSolverLogging();
  ::testing::internal::CaptureStderr();
  LOG(ERROR) << "polynomial.cc: Failed to extract eigenvalues from companion matrix.";
  LOG(WARNING) << "Unable to find the critical points of the interpolating polynomial.";
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

TEST_F(SolverLogging, TheUsersThresholdIsKept) {
  const char* before = std::getenv("GLOG_minloglevel");
  const std::string kept = before ? before : "";
  setenv("GLOG_minloglevel", "0", 1);
  FLAGS_minloglevel = google::GLOG_INFO;
  QuietSolverLogging();
  EXPECT_EQ(FLAGS_minloglevel, google::GLOG_INFO);
  if (before) {
    setenv("GLOG_minloglevel", kept.c_str(), 1);
  } else {
    unsetenv("GLOG_minloglevel");
  }
}

}  // namespace
}  // namespace trms
