// The fit's continuation (FitOptions::loose_continuity_ratio,
// first_stage_hold; docs/identify.md "Angles-only closed-loop logs under
// --init auto") on angles-only closed-loop logs of an open-loop-unstable
// voltage rig, and its options' checks.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "closed_loop_log.h"
#include "test_util.h"
#include "trms/fit.h"

namespace trms {
namespace continuation_test {
namespace {

// Every free constant alternately x f and / f.
Parameters Perturbed(const Parameters& truth, const ParameterSpec& spec, double f) {
  Parameters p = truth;
  int n = 0;
  for (int i : spec.FreeIndices()) p[i] *= (n++ % 2 == 0) ? f : 1 / f;
  return p;
}

// On the walkthrough's angles-only logs (README "Fitting your rig's logs", a
// 0.5 V / 2.5 V dither) the continuation reaches the truth's optimum from
// x / ÷ 2 and x / ÷ 5 (docs/identify.md). These logs are excited far less
// (the closed-loop helper's dither, 0.33 V / 1.7 V, no quantisation): there
// neither fit reaches the optimum from x / ÷ 1.2 on (measured, cost from the
// truth 25380: default 6.3e6 / 1.0e7 / 310301 / 692329 from f = 1.2, 1.5, 2,
// 3; the continuation 199039 / 104228 / 117587 / failed), and what is
// asserted is the comparison at f = 2: the continuation ends at less than
// half the default fit's cost.
TEST(Continuation, AnglesOnlyLogsEndBelowTheDefaultFitFromTheSameStart) {
#if defined(TRMS_SANITIZED_TESTS)
  GTEST_SKIP() << "three 40 s angles-only fits of up to 500 iterations a stage: Release only";
#endif
  const Parameters truth = testing::WithActuator(testing::UnstableRig(), 0.018, 0.0036);
  const ParameterSpec spec = ParameterSpec::Default(truth.structure);
  const std::string angles = "alpha_v,alpha_h";
  const Log a = testing::ClosedLoopLog(truth, ExcitationType::kPrbs, 1, 40.0, 0.001, angles);
  const Log b = testing::ClosedLoopLog(truth, ExcitationType::kMultisine, 2, 40.0, 0.001, angles);
  const std::vector<FitLog> logs = {{"a", &a}, {"b", &b}};
  FitOptions o;
  o.noise_sigma = {1e-3, 1e-3, 0, 0, 0, 0};  // the logs' angle noise [rad]
  o.num_threads = 2;
  o.max_iterations = 500;
  const FitResult at_truth = FitParameters(logs, truth, spec, o);
  ASSERT_TRUE(at_truth.ok()) << at_truth.message;
  const Parameters start = Perturbed(truth, spec, 2.0);
  const FitResult plain = FitParameters(logs, start, spec, o);
  FitOptions c = o;
  c.loose_continuity_ratio = 1;
  c.first_stage_hold = {kA2, kA3, kKtm, kKtt, kKg, kA6, kA7};
  const FitResult cont = FitParameters(logs, start, spec, c);
  std::printf("[ continuation ] cost from the truth %.1f; from x/÷2: default %s %.1f (%d "
              "iterations), continuation %s %.1f (%d iterations)\n",
              at_truth.solver.final_cost, FitStatusName(plain.status), plain.solver.final_cost,
              plain.solver.iterations, FitStatusName(cont.status), cont.solver.final_cost,
              cont.solver.iterations);
  ASSERT_TRUE(std::isfinite(plain.solver.final_cost) && std::isfinite(cont.solver.final_cost));
  EXPECT_EQ(cont.status, FitStatus::kConverged);
  EXPECT_LT(cont.solver.final_cost, 0.5 * plain.solver.final_cost);
  EXPECT_GE(cont.solver.final_cost, at_truth.solver.final_cost * 0.999);
}

TEST(Continuation, InvalidOptionsAreRejected) {
  FitOptions o;
  std::string why;
  o.loose_continuity_ratio = 2;  // looser than the measurements
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("loose continuity"), std::string::npos) << why;
  o.loose_continuity_ratio = 0.001;  // tighter than the last stage
  EXPECT_FALSE(o.IsValid(&why));
  o.loose_continuity_ratio = 0;
  o.first_stage_hold = {kNumParameters};
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("first_stage_hold"), std::string::npos) << why;
}

}  // namespace
}  // namespace continuation_test
}  // namespace trms
