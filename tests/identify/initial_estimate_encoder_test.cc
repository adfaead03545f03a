// `--init auto` on closed-loop ENCODER logs (issue 12): volts-in logs of the
// open-loop-unstable rig in closed loop (closed_loop_log.h) with 1 mrad angle
// noise, the angles quantised to 2048 counts a turn and an encoder zero per
// log (fixed numbers); the parameter file x / 100 off the truth in every free constant.
//
// What is asserted is what the regression achieves on such logs (measured,
// README "Fitting your rig's logs"): a valid start with every free constant
// finite and within a factor 1e6 of the truth (measured here: 3.2e-6 (ktm)
// .. 915 (a3)). Without the acceleration pass's box (max_factor, printed as
// "unboxed") its weak directions ran to 1.5e-15 (kfh) .. 8.8e33 (a5) x the
// truth on these logs, and to 1e-190 .. 1e198 x on the
// CLI's 25 s logs of the same rig. The goal (the fit from this start
// converging, the constants within 3 sigma) is NOT met and not asserted.
#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "closed_loop_log.h"
#include "test_util.h"
#include "trms/excitation.h"
#include "trms/initial_estimate.h"

namespace trms {
namespace {

using testing::ClosedLoopLog;
using testing::UnstableRig;
using testing::WithActuator;

constexpr double kCount = 2 * 3.14159265358979323846 / 2048;  // one encoder count [rad]

// The encoder: the logged angle is the true one plus the encoder's zero,
// rounded to a count.
Log Encoder(Log log, double zero_v, double zero_h) {
  for (StateVector& x : log.x) {
    x(kAlphaV) = kCount * std::round((x(kAlphaV) + zero_v) / kCount);
    x(kAlphaH) = kCount * std::round((x(kAlphaH) + zero_h) / kCount);
  }
  return log;
}

// As initial_estimate_test.cc: every free constant x 100 or / 100 (the
// inertias so that M stays positive definite; ah0 down to stay in its domain).
Parameters FarStart(const Parameters& truth, const ParameterSpec& spec) {
  Parameters p = truth;
  int n = 0;
  for (int i : spec.FreeIndices()) {
    double f = (n++ % 2 == 0) ? 100.0 : 0.01;
    if (i == kA1 || i == kA4 || i == kA5) f = 100.0;
    if (i == kA2 || i == kA3 || i == kA6 || i == kA7 || i == kAh0) f = 0.01;
    p[i] *= f;
  }
  return p;
}

TEST(InitialEstimateEncoder, StartStaysWithinAFactor1e6OnQuantisedClosedLoopLogs) {
  const Parameters truth = WithActuator(UnstableRig(), 0.018, 0.0036);
  const char* const columns = "alpha_v,alpha_h,dalpha_v,dalpha_h,omega_m,omega_t";
  const Log a = Encoder(ClosedLoopLog(truth, ExcitationType::kPrbs, 1, 10.0, 0.001, columns),
                        0.037, -0.021);
  const Log b = Encoder(ClosedLoopLog(truth, ExcitationType::kMultisine, 2, 10.0, 0.001, columns),
                        -0.052, 0.013);
  const ParameterSpec spec = ParameterSpec::Default(truth.structure);
  const Parameters far = FarStart(truth, spec);
  ASSERT_TRUE(ValidateParameters(far).empty());
  InitialEstimateOptions unboxed;
  unboxed.max_factor = 0;  // the acceleration pass without its box (for the print only)
  const InitialEstimate u = EstimateInitialParameters({{"a", &a}, {"b", &b}}, far, spec, unboxed);
  const InitialEstimate e = EstimateInitialParameters({{"a", &a}, {"b", &b}}, far, spec, {});
  EXPECT_TRUE(ValidateParameters(e.start).empty());
  for (int i : spec.FreeIndices()) {
    const double ratio = e.start[i] / truth[i];
    std::printf("%-4s truth %-12.5g start %-12.5g ratio %-10.3g (unboxed %.3g)\n",
                ParameterTable()[i].name, truth[i], e.start[i], ratio, u.start[i] / truth[i]);
    ASSERT_TRUE(std::isfinite(e.start[i])) << ParameterTable()[i].name;
    EXPECT_LT(std::abs(std::log10(std::abs(ratio))), 6.0) << ParameterTable()[i].name;
  }
  std::printf("%zu samples, %d iterations, %.2f s\n", e.num_samples, e.iterations, e.seconds);
}

}  // namespace
}  // namespace trms
