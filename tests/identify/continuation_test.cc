// The fit's continuation (FitOptions::loose_continuity_ratio,
// first_stage_hold; docs/identify.md "Angles-only closed-loop logs under
// --init auto") on angles-only closed-loop logs of an open-loop-unstable
// voltage rig, and its options' checks.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "closed_loop_log.h"
#include "test_util.h"
#include "trms/fit.h"
#include "trms/fit_report.h"
#include "trms/identify.h"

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

// The rig of these tests and its two 40 s angles-only closed-loop logs
// (PRBS seed 1, multisine seed 2; noise 1 mrad).
Parameters AnglesOnlyRig() { return testing::WithActuator(testing::UnstableRig(), 0.018, 0.0036); }
std::vector<IdentifyLog> AnglesOnlyLogs(const Parameters& truth) {
  const std::string angles = "alpha_v,alpha_h";
  return {{"a", testing::ClosedLoopLog(truth, ExcitationType::kPrbs, 1, 40.0, 0.001, angles)},
          {"b", testing::ClosedLoopLog(truth, ExcitationType::kMultisine, 2, 40.0, 0.001, angles)}};
}

// On the walkthrough's angles-only logs (README "Fitting your rig's logs", a
// 0.5 V / 2.5 V dither) the continuation reaches the truth's optimum from
// x / ÷ 2 (docs/identify.md). These logs are excited far less (the
// closed-loop helper's dither, 0.33 V / 1.7 V, no quantisation): there no fit
// of the `first_stage_hold` recipe reaches the optimum from x / ÷ 1.2 on
// (measured; the optimum is at the noise level, cost 7998, which the fit from
// the truth reaches with the continuation at 0.1, the next test; the stiff
// fit from the truth stops at 25380: default 6.3e6 / 1.0e7 / 310301 /
// 692329 from f = 1.2, 1.5, 2, 3; the recipe 199039 / 104228 / 117587 /
// failed), and what is asserted is the comparison at f = 2: the recipe ends
// at less than half the stiff fit's cost.
TEST(Continuation, AnglesOnlyLogsEndBelowTheDefaultFitFromTheSameStart) {
#if defined(TRMS_SANITIZED_TESTS)
  GTEST_SKIP() << "three 40 s angles-only fits of up to 500 iterations a stage: Release only";
#endif
  const Parameters truth = AnglesOnlyRig();
  const ParameterSpec spec = ParameterSpec::Default(truth.structure);
  const std::vector<IdentifyLog> runs = AnglesOnlyLogs(truth);
  const std::vector<FitLog> logs = {{"a", &runs[0].log}, {"b", &runs[1].log}};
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
}

// Angles-only logs from a parameter file (docs/identify.md "Angles-only logs
// from a parameter file"): with no rotor speed in any log, Identify repeats
// a fit worth retrying with the continuation at kAutoLooseContinuity. On
// these logs the stiff fit from the truth stops at a local minimum
// (measured: cost 25380, s^2 3.2, the residual tests flagging both angles of
// both logs); the continuation reaches the noise level (cost 7998, s^2
// 1.00, residuals white), every constant it reports determined within 3
// sigma of the truth.
TEST(Continuation, AnglesOnlyLogsFromAParameterFileAreRetriedWithIt) {
#if defined(TRMS_SANITIZED_TESTS)
  GTEST_SKIP() << "three 40 s angles-only fits: Release only";
#endif
  const Parameters truth = AnglesOnlyRig();
  const ParameterSpec spec = ParameterSpec::Default(truth.structure);
  const std::vector<IdentifyLog> logs = AnglesOnlyLogs(truth);
  IdentifyOptions o;
  o.fit.noise_sigma = {1e-3, 1e-3, 0, 0, 0, 0};
  o.fit.num_threads = 2;
  o.fit.max_iterations = 500;
  o.validate_training = false;
  const IdentifyResult r = Identify(logs, {}, truth, spec, o);
  const ContinuationRetry& retry = r.continuation_retry;
  std::printf("[ continuation ] angles-only from the truth: stiff %s, cost %.1f, s^2 %.3f (%d "
              "iterations); kept %s, cost %.1f, s^2 %.3f (%d iterations)\n",
              FitStatusName(retry.stiff_status), retry.stiff_cost, retry.stiff_residual_variance,
              retry.stiff_iterations, FitStatusName(r.fit.status), r.fit.solver.final_cost,
              r.fit.residual_variance, r.fit.solver.iterations);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_TRUE(retry.tried);
  EXPECT_TRUE(retry.kept);
  EXPECT_EQ(retry.retry_status, FitStatus::kConverged);
  EXPECT_EQ(retry.retry_cost, r.fit.solver.final_cost);
  EXPECT_EQ(r.loose_continuity_ratio, kAutoLooseContinuity);
  EXPECT_GT(retry.stiff_residual_variance, 2.0);  // the stiff fit's local minimum
  EXPECT_LT(r.fit.residual_variance, 1.05);
  EXPECT_TRUE(r.missed_channels.empty());
  for (size_t q = 0; q < r.fit.free.size(); ++q) {
    const int i = r.fit.free[q];
    if (!r.fit.IsIdentifiable(i) || !std::isfinite(r.fit.std_error[q])) continue;
    EXPECT_LE(std::abs(r.fit.estimate[i] - truth[i]), 3 * r.fit.std_error[q])
        << ParameterTable()[i].name << " " << r.fit.estimate[i] << " against " << truth[i];
  }
  // The summary line and report.json say so.
  EXPECT_NE(IdentifyReportText(r, o).find("no rotor speed in the logs and the stiff fit converged "
                                          "at cost "),
            std::string::npos);
  EXPECT_NE(IdentifyReportText(r, o).find("repeated with --loose-continuity 0.1, kept (converged"),
            std::string::npos);
  ReportContext context;
  context.train_paths = {"a.csv", "b.csv"};
  const nlohmann::json j = nlohmann::json::parse(IdentifyReportJson(r, o, logs, {}, context));
  const nlohmann::json& jr = j.at("solver").at("continuation_retry");
  EXPECT_TRUE(jr.at("tried").get<bool>());
  EXPECT_TRUE(jr.at("kept").get<bool>());
  EXPECT_EQ(jr.at("stiff_status").get<std::string>(), "converged");
  EXPECT_DOUBLE_EQ(jr.at("stiff_final_cost").get<double>(), retry.stiff_cost);
  EXPECT_DOUBLE_EQ(j.at("options").at("loose_continuity_ratio").get<double>(), kAutoLooseContinuity);
  // Off: the stiff fit is the result.
  IdentifyOptions stiff_options = o;
  stiff_options.loose_continuity_auto = false;
  const IdentifyResult stiff = Identify(logs, {}, truth, spec, stiff_options);
  EXPECT_FALSE(stiff.continuation_retry.tried);
  EXPECT_EQ(stiff.loose_continuity_ratio, 0.0);
  EXPECT_EQ(stiff.fit.solver.final_cost, retry.stiff_cost);
  EXPECT_FALSE(stiff.missed_channels.empty());
}

FitResult Ended(FitStatus status, double cost) {
  FitResult f;
  f.status = status;
  f.solver.final_cost = cost;
  return f;
}

// The measured case of KeepRetry's comment: from x / 5 the stiff
// fit converged at a local minimum (s^2 35) and the retry reached the
// iteration limit 67 x lower; the failure with its "raise the iteration
// limit" is the result, not the local minimum.
TEST(Continuation, ARetryFarBelowAConvergedStiffFitIsKeptUnconverged) {
  const FitStatus ok = FitStatus::kConverged, limit = FitStatus::kIterationLimit;
  EXPECT_TRUE(KeepRetry(Ended(ok, 280491.82), Ended(limit, 4195.23)));
  // Not far below: the converged stiff fit stays.
  EXPECT_FALSE(KeepRetry(Ended(ok, 8000), Ended(limit, 7000)));
  // Both converged, or neither: the lower.
  EXPECT_TRUE(KeepRetry(Ended(ok, 27861.72), Ended(ok, 7998.39)));
  EXPECT_FALSE(KeepRetry(Ended(ok, 7998.39), Ended(ok, 7998.40)));
  EXPECT_TRUE(KeepRetry(Ended(limit, 10184.40), Ended(limit, 10000)));
  EXPECT_FALSE(KeepRetry(Ended(limit, 4151.6), Ended(limit, 4153.88)));
  // A converged retry beats an unconverged stiff fit, even above it.
  EXPECT_TRUE(KeepRetry(Ended(limit, 4000), Ended(ok, 4100)));
  // A fit Ceres never evaluated (cost -1) ranks last.
  EXPECT_FALSE(KeepRetry(Ended(limit, 4151.6), Ended(FitStatus::kFailed, -1)));
  EXPECT_TRUE(KeepRetry(Ended(FitStatus::kFailed, -1), Ended(limit, 4151.6)));
}

// A failed fit whose retry ran names the flags that went further
// (docs/identify.md "Measured in session 21"); a failure without the retry,
// or a retry that succeeded, does not.
TEST(Continuation, AFailedRetryPointsToTheFarStartRecipe) {
  IdentifyResult r;
  r.ok = false;
  r.message = "the fit reached the iteration limit (3000) before converging";
  r.continuation_retry.tried = true;
  r.continuation_retry.kept = true;
  r.continuation_retry.retry_status = FitStatus::kIterationLimit;
  r.continuation_retry.retry_cost = 4195.23;
  const IdentifyOptions o;
  const std::string text = IdentifyReportText(r, o);
  EXPECT_NE(text.find(AnglesOnlyFarStartHint()), std::string::npos) << text;
  EXPECT_NE(AnglesOnlyFarStartHint().find("--first-stage-fix a2,a3,ktm,ktt,kg,a6,a7"),
            std::string::npos);
  r.continuation_retry.tried = false;
  EXPECT_EQ(IdentifyReportText(r, o).find("hint: from a far start"), std::string::npos);
  r.continuation_retry.tried = true;
  r.ok = true;
  EXPECT_EQ(IdentifyReportText(r, o).find("hint: from a far start"), std::string::npos);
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
