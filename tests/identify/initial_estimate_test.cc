// Tests of `--init auto` (initial_estimate.h): a rig nobody has a good start
// for. Volts-in logs from trms's own model with the actuator, a gravity
// moment that makes the hover open-loop unstable, closed-loop excitation,
// encoder-quantised angles; the parameter file is x / 100 off the truth in
// every free constant.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "closed_loop_log.h"
#include "test_util.h"
#include "trms/errors.h"
#include "trms/excitation.h"
#include "trms/identify.h"
#include "trms/initial_estimate.h"

namespace trms {
namespace initial_estimate_test {
namespace {

using ::testing::HasSubstr;
using testing::ClosedLoopLog;
using testing::UnstableRig;
using testing::WithActuator;

const char* const kFullState = "alpha_v,alpha_h,dalpha_v,dalpha_h,omega_m,omega_t";

Parameters VoltageRig() { return WithActuator(UnstableRig(), 0.018, 0.0036); }



using testing::FarStart;

TEST(InitialEstimate, InitKindNames) {
  EXPECT_EQ(ParseInitKind("auto"), InitKind::kAuto);
  EXPECT_EQ(ParseInitKind("params"), InitKind::kParams);
  EXPECT_STREQ(InitKindName(InitKind::kAuto), "auto");
  try {
    ParseInitKind("foo");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("`init`"));
    EXPECT_THAT(e.what(), HasSubstr("'foo'"));
  }
}

// The equation-error start alone, on noise-free full-state logs of the
// volts-in unstable rig in closed loop, from x / 100: every free constant
// within a factor 5 of the truth, the pitch and tail-rotor constants within
// 10 % (measured: 0.24 (a3) .. 1.24 (kg); the yaw and main-rotor constants
// share a scale that only the small coupling terms pin, ~0.64 here, see
// initial_estimate.h).
TEST(InitialEstimate, EquationErrorRecoversTheConstantsFromFarOff) {
  const Parameters truth = VoltageRig();
  const Log a = ClosedLoopLog(truth, ExcitationType::kPrbs, 1, 20.0, 0.0, kFullState);
  const Log b = ClosedLoopLog(truth, ExcitationType::kMultisine, 2, 20.0, 0.0, kFullState);
  const ParameterSpec spec = ParameterSpec::Default(truth.structure);
  const Parameters far = FarStart(truth, spec);
  ASSERT_TRUE(ValidateParameters(far).empty());
  const InitialEstimate e = EstimateInitialParameters({{"a", &a}, {"b", &b}}, far, spec, {});
  EXPECT_TRUE(ValidateParameters(e.start).empty());
  for (int i : spec.FreeIndices()) {
    const double ratio = e.start[i] / truth[i];
    std::printf("%-4s truth %-12.5g start %-12.5g ratio %.3f\n", ParameterTable()[i].name, truth[i],
                e.start[i], ratio);
    EXPECT_GT(ratio, 0.2) << ParameterTable()[i].name;
    EXPECT_LT(ratio, 5.0) << ParameterTable()[i].name;
  }
  for (int i : {kA1, kA6, kB1, kKfv, kKth, kKtt, kBv, kFv, kBtr, kKut, kAh0}) {
    EXPECT_NEAR(e.start[i] / truth[i], 1.0, 0.1) << ParameterTable()[i].name;
  }
  // Fixed constants keep the file's values.
  for (int i = 0; i < kNumParameters; ++i) {
    if (!spec.free[i]) {
      EXPECT_EQ(e.start[i], far[i]) << ParameterTable()[i].name;
    }
  }
  std::printf("rms %g %g %g %g; %zu samples, %d iterations, %.2f s\n", e.equation_rms[0],
              e.equation_rms[1], e.equation_rms[2], e.equation_rms[3], e.num_samples, e.iterations,
              e.seconds);
}

}  // namespace
}  // namespace initial_estimate_test
}  // namespace trms


namespace trms {
namespace initial_estimate_test {
namespace {

// Logs the regression cannot use: named, with the missing column.
TEST(InitialEstimate, AnglesOnlyAndMismatchedLogsAreRejected) {
  const Parameters truth = VoltageRig();
  Log angles = ClosedLoopLog(truth, ExcitationType::kPrbs, 1, 5.0, 0.001, "alpha_v,alpha_h");
  angles.source = "rig_angles.csv";
  const ParameterSpec spec = ParameterSpec::Default(truth.structure);
  try {
    EstimateInitialParameters({{"angles", &angles}}, truth, spec, {});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("rig_angles.csv"));
    EXPECT_THAT(e.what(), HasSubstr("omega_m"));
    EXPECT_THAT(e.what(), HasSubstr("`init`"));
  }
  Log volts = ClosedLoopLog(truth, ExcitationType::kPrbs, 1, 5.0, 0.001, kFullState);
  EXPECT_THROW(EstimateInitialParameters({{"v", &volts}}, UnstableRig(), ParameterSpec::Default(), {}),
               InputError);
  InitialEstimateOptions bad;
  bad.smoothing_sigma = 0;
  EXPECT_THROW(EstimateInitialParameters({{"v", &volts}}, truth, spec, bad), InputError);
}

}  // namespace
}  // namespace initial_estimate_test
}  // namespace trms

namespace trms {
namespace initial_estimate_test {
namespace {

// The yaw inertia's split (a4 cos^2 + a5): closed-loop logs hold the pitch
// near 0.6 rad, so they determine only its value there. On noisy, quantised
// logs the regression's a5 collapses (measured on the 40 s logs of
// docs/identify.md: 9e-7 x the truth), a start on the edge of the domain;
// the split is then the parameter file's, the value at the logs' mean pitch
// kept.
TEST(InitialEstimate, ACollapsedYawInertiaSplitIsTheFilesOne) {
  const Parameters truth = VoltageRig();
  std::vector<Log> logs;
  for (uint64_t seed : {1, 2}) {
    Log log = ClosedLoopLog(truth, seed == 1 ? ExcitationType::kPrbs : ExcitationType::kMultisine,
                            seed, 20.0, 0.001, kFullState);
    const double q = 2 * M_PI / 2048;
    for (StateVector& x : log.x) {
      for (int c : {kAlphaV, kAlphaH}) x(c) = q * std::round(x(c) / q);
    }
    logs.push_back(std::move(log));
  }
  const ParameterSpec spec = ParameterSpec::Default(truth.structure);
  const Parameters far = FarStart(truth, spec);
  const InitialEstimate e =
      EstimateInitialParameters({{"a", &logs[0]}, {"b", &logs[1]}}, far, spec, {});
  ASSERT_TRUE(ValidateParameters(e.start).empty());
  std::printf("a4 %.4g a5 %.4g (truth %.4g %.4g), split from the file: %d\n", e.start[kA4],
              e.start[kA5], truth[kA4], truth[kA5], e.yaw_inertia_split_from_params ? 1 : 0);
  ASSERT_TRUE(e.yaw_inertia_split_from_params);
  double c2 = 0;
  size_t n = 0;
  for (const Log& log : logs) {
    for (const StateVector& x : log.x) {
      c2 += std::cos(x(kAlphaV)) * std::cos(x(kAlphaV));
      ++n;
    }
  }
  c2 /= static_cast<double>(n);
  const double share = e.start[kA5] / (e.start[kA4] * c2 + e.start[kA5]);
  const double file_share = far[kA5] / (far[kA4] * c2 + far[kA5]);
  EXPECT_NEAR(share, file_share, 0.02 * file_share);  // c2 here over every sample, there the regression's
}

}  // namespace
}  // namespace initial_estimate_test
}  // namespace trms
