// Tests of the identification (fit.h, shooting.h, identify.h, validation.h):
// exact Jacobians, recovery of a known parameter set with and without noise,
// identifiability with angles-only logs, covariance against a Monte-Carlo
// spread, bad input.
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include "test_util.h"
#include "trms/errors.h"
#include "trms/experiment.h"
#include "trms/fit.h"
#include "trms/identify.h"
#include "trms/offsets.h"
#include "trms/shooting.h"
#include "trms/validation.h"

namespace trms {
namespace fit_test {
namespace {

using testing::SourcePath;

Parameters Truth() { return LoadParameters(SourcePath("data/params/true_example.yaml")); }

// An experiment around the hover of `p`, simulated by CVODE.
Log MakeLog(const Parameters& p, ExcitationType type, uint64_t seed, double duration,
            double noise, const std::string& columns = "", double rtol = 1e-9) {
  const Equilibrium hover = ComputeEquilibrium(p, 0, 0);
  EXPECT_TRUE(hover.converged);
  ExcitationOptions eo;
  eo.type = type;
  eo.duration = duration;
  eo.seed = seed;
  const Log inputs = InputsFromExcitation(MakeExcitation(hover.u, eo));
  ExperimentOptions xo;
  xo.simulator.rtol = rtol;
  xo.simulator.atol = rtol * 1e-2;
  xo.noise_sigma = noise;
  xo.noise_seed = seed;
  if (!columns.empty()) xo.columns = ParseStateColumns(columns);
  Log log = SimulateExperiment(p, hover.x, inputs, xo);
  log.source = "test_" + std::to_string(seed);
  return log;
}

int FreePos(const FitResult& r, int i) {
  for (size_t q = 0; q < r.free.size(); ++q) {
    if (r.free[q] == i) return static_cast<int>(q);
  }
  return -1;
}

// ---------------------------------------------------------------------------
// Residuals

TEST(RobustResidual, SquareIsTheLoss) {
  for (double r : {-7.0, -2.5, -0.3, 0.0, 1e-6, 0.9, 3.0, 40.0}) {
    const double a = 1.5, s = r * r;
    EXPECT_DOUBLE_EQ(RobustResidual(r, LossType::kNone, a), r);
    const double huber = s <= a * a ? s : 2 * a * std::sqrt(s) - a * a;
    EXPECT_NEAR(std::pow(RobustResidual(r, LossType::kHuber, a), 2), huber, 1e-12 * (1 + huber));
    const double cauchy = a * a * std::log1p(s / (a * a));
    EXPECT_NEAR(std::pow(RobustResidual(r, LossType::kCauchy, a), 2), cauchy,
                1e-12 * (1 + cauchy));
    // The sign of the residual is kept.
    EXPECT_GE(RobustResidual(r, LossType::kCauchy, a) * r, 0.0);
  }
}

// The exact (autodiff) Jacobians of a segment's cost against central finite
// differences, for every parameter block, with and without continuity, a
// subset of channels, substeps and the robust losses.
TEST(ShootingSegmentCost, JacobiansMatchFiniteDifferences) {
  const Parameters truth = Truth();
  const Log log = MakeLog(truth, ExcitationType::kPrbs, 5, 2.0, 0.001);
  std::array<double, kNumParameters> scale{}, theta{};
  std::array<bool, kNumParameters> log_scale{};
  for (int i = 0; i < kNumParameters; ++i) {
    log_scale[i] = ParameterTable()[i].lower >= 0;
    scale[i] = std::abs(NominalParameters()[i]);
    // A point away from the data's parameters (residuals far from zero).
    theta[i] = log_scale[i] ? std::log(1.1 * truth[i] / scale[i]) : 0.9 * truth[i] / scale[i];
  }
  struct Case {
    bool continuity;
    std::vector<int> channels;
    int substeps;
    LossType loss;
    bool compact;  // the 24-slot block of the default free set (else all 29)
  };
  const std::vector<Case> cases = {
      {true, {0, 1, 2, 3, 4, 5}, 1, LossType::kNone, true},
      {true, {0, 1, 2, 3, 4, 5}, 1, LossType::kNone, false},
      {false, {0, 1}, 2, LossType::kNone, true},
      {true, {0, 1, 4}, 1, LossType::kHuber, false},
      {true, {1, 5}, 3, LossType::kCauchy, true},
  };
  // The compact block: the default free parameters in slots 0..23, the
  // fixed ones constant (at 1.1 x the truth, as the theta point above).
  std::array<double, kNumParameters> theta_compact{};
  std::array<int, kNumParameters> slot_compact{};
  slot_compact.fill(-1);
  Parameters constant = truth;
  {
    int k = 0;
    for (int i = 0; i < kNumParameters; ++i) {
      if (ParameterSpec::Default().free[i]) {  // Table I's model: no structural parameter
        slot_compact[i] = k;
        theta_compact[k++] = theta[i];
      } else {
        constant[i] = log_scale[i] ? scale[i] * std::exp(theta[i]) : scale[i] * theta[i];
      }
    }
    ASSERT_EQ(k, kCompactBlock);
  }
  for (const Case& c : cases) {
    SegmentData d;
    d.log = &log;
    d.k_begin = 40;
    d.k_end = 90;  // 0.5 s
    d.measure_last = !c.continuity;
    d.continuity = c.continuity;
    for (int ch : c.channels) {
      d.channels[d.num_channels++] = ch;
      d.inv_sigma[ch] = 1.0 / (1e-3 * NoiseScale(ch));
    }
    for (int i = 0; i < kNx; ++i) d.inv_sigma_continuity[i] = 1.0 / (1e-4 * NoiseScale(i));
    d.substeps = c.substeps;
    d.loss = c.loss;
    d.loss_scale = 1.0;
    d.scale = scale;
    d.log_scale = log_scale;
    if (c.compact) {
      d.block_size = kCompactBlock;
      d.slot = slot_compact;
      d.constant = constant;
    }
    ShootingSegmentCost cost(d);
    ASSERT_EQ(cost.num_residuals(), d.NumResiduals());
    StateVector s0 = log.x[d.k_begin], s1 = log.x[d.k_end];
    s0(kDAlphaV) += 0.02;
    s1(kOmegaM) += 1.0;
    std::vector<const double*> params = {s0.data(), c.compact ? theta_compact.data() : theta.data()};
    if (c.continuity) params.push_back(s1.data());
    // The checker's Ridders differences start from a step of 1e-4 of each
    // value: its default 1e-2 is coarse for the friction's tanh(v / 0.01)
    // when v is a few hundredths of a rad/s.
    ceres::NumericDiffOptions nd;
    nd.ridders_relative_initial_step_size = 1e-4;
    const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
    const ceres::GradientChecker checker(&cost, no_manifolds, nd);
    ceres::GradientChecker::ProbeResults results;
    checker.Probe(params.data(), 1e-6, &results);
    ASSERT_TRUE(results.return_value);
    // Per column, relative to the column's largest entry: the checker's own
    // entry-wise relative error flags entries 1e-8 of their column's size
    // that differ by finite-difference noise (~1e-10 absolute).
    for (size_t b = 0; b < params.size(); ++b) {
      const Eigen::MatrixXd& Ja = results.jacobians[b];
      const Eigen::MatrixXd& Jn = results.numeric_jacobians[b];
      ASSERT_EQ(Ja.rows(), cost.num_residuals());
      for (int col = 0; col < Ja.cols(); ++col) {
        const double colmax = Jn.col(col).cwiseAbs().maxCoeff();
        const double err = (Ja.col(col) - Jn.col(col)).cwiseAbs().maxCoeff();
        // Huber's residual is C1 but not C2 at |r| = a, which Ridders'
        // extrapolation (it assumes a smooth function) resolves less well.
        const double tol = c.loss == LossType::kHuber ? 2e-5 : 1e-6;
        EXPECT_LE(err, tol * colmax + 1e-12)
            << "block " << b << " column " << col << " (compact " << c.compact << ", continuity "
            << c.continuity << ", loss "
            << LossTypeName(c.loss) << ", substeps " << c.substeps << ")";
      }
    }
    // The same point through the other block layout: the same residuals.
    {
      SegmentData other = d;
      other.block_size = c.compact ? kNumParameters : kCompactBlock;
      other.slot = c.compact ? IdentitySlots() : slot_compact;
      other.constant = constant;
      ShootingSegmentCost cost2(other);
      std::vector<const double*> p2 = params;
      p2[1] = c.compact ? theta.data() : theta_compact.data();
      Eigen::VectorXd r1(cost.num_residuals()), r2(cost.num_residuals());
      ASSERT_TRUE(cost.Evaluate(params.data(), r1.data(), nullptr));
      ASSERT_TRUE(cost2.Evaluate(p2.data(), r2.data(), nullptr));
      EXPECT_LT((r1 - r2).cwiseAbs().maxCoeff(), 1e-9 * (1 + r1.cwiseAbs().maxCoeff()));
    }
    // The continuity block's Jacobian is -diag(1 / sigma^cont) on the last rows.
    if (c.continuity) {
      const auto& J = results.jacobians[2];
      EXPECT_DOUBLE_EQ(J(d.NumMeasurementResiduals() + 3, 3), -d.inv_sigma_continuity[3]);
      EXPECT_DOUBLE_EQ(J(0, 0), 0.0);
    }
  }
}

// ---------------------------------------------------------------------------
// Noise levels, validation scores

TEST(NoiseEstimate, RecoversWhiteNoiseOnASmoothSignal) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0, 1);
  for (double sigma : {1e-3, 0.1}) {
    std::vector<double> y(6000);
    for (size_t k = 0; k < y.size(); ++k) {
      const double t = 0.01 * static_cast<double>(k);
      y[k] = 0.3 * std::sin(2 * M_PI * 0.4 * t) + 0.1 * std::sin(2 * M_PI * 1.3 * t) +
             sigma * normal(rng);
    }
    EXPECT_NEAR(EstimateNoiseSigma(y), sigma, 0.05 * sigma);
  }
  EXPECT_EQ(EstimateNoiseSigma({1.0, 2.0}), 0.0);
}

TEST(Validation, FitPercentAndRmse) {
  const std::vector<double> y = {0, 1, 2, 3};
  EXPECT_DOUBLE_EQ(FitPercent(y, y), 100.0);
  EXPECT_NEAR(FitPercent(y, {1.5, 1.5, 1.5, 1.5}), 0.0, 1e-12);  // the mean: 0 %
  EXPECT_DOUBLE_EQ(Rmse(y, {1, 2, 3, 4}), 1.0);
  EXPECT_TRUE(std::isnan(FitPercent({2, 2, 2}, {2, 2, 2})));  // constant y: undefined
  EXPECT_TRUE(std::isnan(FitPercent(y, {1, 2})));
}

// A perfect model's fit % against a noisy channel: 100 (1 - sigma / std(y)).
TEST(Validation, NoiseLimitedFitPercent) {
  const std::vector<double> y = {-1, 1, -1, 1};  // std 1
  EXPECT_NEAR(NoiseLimitedFitPercent(y, 0.1), 90.0, 1e-12);
  EXPECT_TRUE(std::isnan(NoiseLimitedFitPercent(y, 0)));
  EXPECT_TRUE(std::isnan(NoiseLimitedFitPercent({2, 2, 2}, 0.1)));
  // The expected fit of the noise-free signal to its noisy measurement.
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.05);
  std::vector<double> clean(20000), noisy(20000);
  for (size_t k = 0; k < clean.size(); ++k) {
    clean[k] = std::sin(0.01 * static_cast<double>(k));
    noisy[k] = clean[k] + noise(rng);
  }
  EXPECT_NEAR(FitPercent(noisy, clean), NoiseLimitedFitPercent(noisy, 0.05), 0.1);
}

// ---------------------------------------------------------------------------
// Recovery

// The shipped example: two 60 s training logs with noise, simulated from a
// parameter set 20-30 % away from Table I; the fit starts at Table I.
TEST(Fit, RecoversTheExampleParametersWithinThreeStandardErrors) {
  const Parameters truth = Truth();
  std::vector<IdentifyLog> train = {
      {"train_multisine.csv", ReadLog(SourcePath("data/logs/train_multisine.csv"))},
      {"train_prbs.csv", ReadLog(SourcePath("data/logs/train_prbs.csv"))}};
  std::vector<IdentifyLog> held = {
      {"validate_chirp.csv", ReadLog(SourcePath("data/logs/validate_chirp.csv"))}};
  IdentifyOptions o;
  o.fit.num_threads = 2;
  const IdentifyResult r = Identify(train, held, NominalParameters(), ParameterSpec::Default(), o);
  ASSERT_TRUE(r.ok) << r.message;
  const FitResult& fit = r.fit;
  EXPECT_EQ(fit.status, FitStatus::kConverged);
  // Residuals at the noise level: the estimated noise levels and the model are right.
  EXPECT_NEAR(fit.residual_variance, 1.0, 0.05);
  int identifiable = 0;
  for (size_t q = 0; q < fit.free.size(); ++q) {
    const int i = fit.free[q];
    if (!fit.IsIdentifiable(i)) continue;
    ++identifiable;
    ASSERT_TRUE(std::isfinite(fit.std_error[q])) << ParameterTable()[i].name;
    EXPECT_LE(std::abs(fit.estimate[i] - truth[i]), 3 * fit.std_error[q])
        << ParameterTable()[i].name << ": estimate " << fit.estimate[i] << ", truth " << truth[i]
        << ", std error " << fit.std_error[q];
    // Far from the start: the fit moved (Table I is 20-30 % away).
    EXPECT_LT(std::abs(fit.estimate[i] - truth[i]), std::abs(NominalParameters()[i] - truth[i]));
  }
  // With all six channels measured every default-free parameter is determined.
  EXPECT_EQ(identifiable, 24);
  EXPECT_TRUE(fit.unidentifiable.empty());
  // The fixed parameters stay exactly at their start.
  for (int i : {kLm, kLt, kH, kRmr, kEpsF}) EXPECT_EQ(fit.estimate[i], NominalParameters()[i]);
  // Held-out chirp: fit >= 95 % on the outputs y = (alpha_v, alpha_h).
  ASSERT_EQ(r.validation.size(), 3u);
  const LogValidation& v = r.validation[2];
  EXPECT_TRUE(v.held_out);
  ASSERT_TRUE(v.ok());
  std::map<int, double> fitp;
  for (const ChannelScore& s : v.scores) fitp[s.channel] = s.fit_percent;
  EXPECT_GE(fitp.at(kAlphaV), 95.0);
  EXPECT_GE(fitp.at(kAlphaH), 95.0);
  // The rotor speeds too (they carry most of the thrust information).
  EXPECT_GE(fitp.at(kOmegaM), 95.0);
  EXPECT_GE(fitp.at(kOmegaT), 95.0);

  // The reduced information matrix (block Schur elimination of the states)
  // and ceres::Covariance (QR of the compressed problem) agree:
  // cov(u) = s^2 F^-1 (u = p / analysis_scale).
  const int nf = static_cast<int>(fit.free.size());
  const Eigen::MatrixXd Finv = fit.singular_vectors *
                               fit.singular_values.cwiseAbs2().cwiseInverse().asDiagonal() *
                               fit.singular_vectors.transpose();
  for (int a = 0; a < nf; ++a) {
    const int i = fit.free[a];
    const double var_u = fit.covariance(a, a) / (fit.analysis_scale[i] * fit.analysis_scale[i]);
    EXPECT_NEAR(var_u / (fit.residual_variance * Finv(a, a)), 1.0, 1e-6)
        << ParameterTable()[i].name;
  }
}

TEST(Fit, NoiseFreeLogsRecoverTheTruthToOnePpm) {
  // CVODE at rtol 1e-11 and RK4 with 4 substeps per 10 ms sample: both
  // integration errors are ~1e-9 relative, so the residual model matches the
  // data (with 1 substep the RK4 truncation error alone biases the estimates
  // by up to 3e-4 relative; with 2 by 6e-6; docs/identify.md).
  const Parameters truth = Truth();
  const Log a = MakeLog(truth, ExcitationType::kMultisine, 1, 10.0, 0.0, "", 1e-11);
  const Log b = MakeLog(truth, ExcitationType::kPrbs, 2, 10.0, 0.0, "", 1e-11);
  FitOptions o;
  o.num_threads = 2;
  o.substeps = 4;
  for (int c = 0; c < kNx; ++c) o.noise_sigma[c] = 1e-3 * NoiseScale(c);  // weights
  o.function_tolerance = 1e-15;
  o.parameter_tolerance = 1e-12;
  o.gradient_tolerance = 1e-16;
  const FitResult r = FitParameters({{"a", &a}, {"b", &b}}, NominalParameters(),
                                    ParameterSpec::Default(), o);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_TRUE(r.unidentifiable.empty());
  for (int i : r.free) {
    EXPECT_NEAR(r.estimate[i] / truth[i], 1.0, 1e-6) << ParameterTable()[i].name;
  }
  // The initial states too.
  EXPECT_LT((r.logs[0].x0 - a.x[0]).cwiseAbs().maxCoeff(), 1e-6);
}

// A rig that measures only the angles: the rotor speeds' scale is then fixed
// only by the weak inertial coupling, and the thrust and drag coefficients of
// the main rotor move together with it. The report must flag them, give them
// no standard error, and --auto-fix must end with a determined fit.
TEST(Fit, AnglesOnlyLogsFlagTheRotorScale) {
  const Parameters truth = Truth();
  const double seconds = trms::testing::LogSeconds(20.0, 10.0);
  std::vector<IdentifyLog> train = {
      {"ms", MakeLog(truth, ExcitationType::kMultisine, 1, seconds, 0.001, "alpha_v,alpha_h")},
      {"prbs", MakeLog(truth, ExcitationType::kPrbs, 2, seconds, 0.001, "alpha_v,alpha_h")}};
  IdentifyOptions o;
  o.fit.num_threads = 2;
  o.auto_fix = true;
  o.validate_training = false;
  const IdentifyResult r = Identify(train, {}, NominalParameters(), ParameterSpec::Default(), o);
  ASSERT_GE(r.rounds.size(), 2u) << r.message;
  // Round 1 flagged (at least) the main rotor's scale direction.
  const std::vector<int>& flagged = r.rounds[0].unidentifiable;
  ASSERT_FALSE(flagged.empty());
  const std::set<int> rotor_scale = {kKfv, kKtv, kKtm, kA7, kBmr};
  int in_rotor = 0;
  for (int i : flagged) in_rotor += rotor_scale.count(i) ? 1 : 0;
  EXPECT_GE(in_rotor, 2);
  ASSERT_FALSE(r.rounds[0].fixed_after.empty());
  // The final round is determined, and nothing flagged carries a std error.
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_TRUE(r.fit.unidentifiable.empty());
  EXPECT_FALSE(r.auto_fixed.empty());
  for (int i : r.auto_fixed) {
    EXPECT_FALSE(r.fit.spec.free[i]);
    EXPECT_EQ(r.fit.estimate[i], NominalParameters()[i]);  // held at INIT
  }
  bool warned = false;
  for (const std::string& w : r.warnings) warned = warned || w.find("conditional") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(Fit, FlaggedParametersGetNoStandardError) {
  // A short multisine with the tail input held at its hover value: the tail
  // rotor runs at a constant speed, so its drag, friction and inertia are not
  // excited.
  const Parameters truth = Truth();
  Log log = MakeLog(truth, ExcitationType::kMultisine, 3, 8.0, 0.001);
  const Equilibrium hover = ComputeEquilibrium(truth, 0, 0);
  Log inputs = log;
  for (auto& u : inputs.u) u(kTauT) = hover.u(kTauT);
  ExperimentOptions xo;
  xo.noise_sigma = 0.001;
  log = SimulateExperiment(truth, hover.x, inputs, xo);
  FitOptions o;
  o.num_threads = 2;
  ParameterSpec spec = ParameterSpec::Default();
  const FitResult r = FitParameters({{"short", &log}}, truth, spec, o);
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_FALSE(r.unidentifiable.empty());
  std::string names;
  for (int i : r.unidentifiable) names += std::string(" ") + ParameterTable()[i].name;
  const std::set<int> tail = {kA6, kKth, kBtr};  // the tail rotor's own equation
  EXPECT_TRUE(std::any_of(r.unidentifiable.begin(), r.unidentifiable.end(),
                          [&](int i) { return tail.count(i) > 0; }))
      << "flagged:" << names;
  for (int i : r.unidentifiable) {
    const int q = FreePos(r, i);
    ASSERT_GE(q, 0);
    EXPECT_TRUE(std::isnan(r.std_error[q])) << ParameterTable()[i].name;
    EXPECT_TRUE(std::isnan(r.covariance(q, q)));
    EXPECT_TRUE(!(r.relative_std_error[q] <= o.identifiability_threshold) ||
                std::any_of(r.null_directions.begin(), r.null_directions.end(),
                            [&](const NullDirection& nd) {
                              return std::any_of(nd.dominant.begin(), nd.dominant.end(),
                                                 [&](const auto& c) { return c.first == i; });
                            }));
  }
  for (const NullDirection& nd : r.null_directions) {
    EXPECT_TRUE(nd.singular_value <= o.rank_tolerance * r.singular_values(0) ||
                nd.relative_std > o.identifiability_threshold);
    EXPECT_GE(nd.suggest_fix, 0);
  }
}

// --init auto's computed start can be far from the estimate; such a fit is
// repeated from its estimate (identify.cc FarFromStart: a second round). A
// start the user gave (--init params) is not repeated.
TEST(Identify, AFarAutoStartIsRepeatedFromTheEstimateForTheAnalysis) {
  const Parameters truth = Truth();
  const double seconds = trms::testing::LogSeconds(8.0, 4.0);
  std::vector<IdentifyLog> train = {
      {"ms", MakeLog(truth, ExcitationType::kMultisine, 1, seconds, 0.001)},
      {"prbs", MakeLog(truth, ExcitationType::kPrbs, 2, seconds, 0.001)}};
  IdentifyOptions o;
  o.fit.num_threads = 2;
  o.validate_training = false;
  o.init = InitKind::kAuto;
  const IdentifyResult r = Identify(train, {}, truth, ParameterSpec::Default(), o);
  ASSERT_TRUE(r.ok) << r.message;
  // r.fit.start is the computed start; far: a free constant ended outside
  // [1/2, 2] x it. With the 8 s logs the weakly pinned group starts far from
  // its estimate, so the repeat runs and converges. The sanitizer build's
  // 4 s logs give a start that differs between machines: near on one (then
  // the fit must not be repeated), far from nine constants on CI's, where
  // the repeat ran and reported 0 iterations or did not converge -- the test
  // only saw recentring_iterations == 0. There the repeat must have been
  // made; either outcome is reported.
  std::string far_names;
  for (int i : r.fit.free) {
    const double s = std::abs(r.fit.start[i]), e = std::abs(r.fit.estimate[i]);
    if (s > 0 && !(e >= 0.5 * s && e <= 2 * s)) far_names += std::string(" ") + ParameterTable()[i].name;
  }
  const Recentring how = r.fit.solver.recentring;
  std::cout << "recentring: " << RecentringName(how) << ", " << r.fit.solver.recentring_iterations
            << " of " << r.fit.solver.iterations << " iterations; far from the start:"
            << (far_names.empty() ? " none" : far_names) << "\n";
#ifndef TRMS_SANITIZED_TESTS
  EXPECT_FALSE(far_names.empty()) << "the computed start is within [1/2, 2] x every estimate";
  EXPECT_EQ(how, Recentring::kRepeated) << RecentringName(how);
#endif
  if (!far_names.empty()) {
    EXPECT_NE(how, Recentring::kNone) << "far from the start:" << far_names;
  } else {
    EXPECT_EQ(how, Recentring::kNone);
  }
  if (how == Recentring::kRepeated) {
    EXPECT_GE(r.fit.solver.recentring_iterations, 0);
    EXPECT_LT(r.fit.solver.recentring_iterations, r.fit.solver.iterations);
  } else {
    EXPECT_EQ(r.fit.solver.recentring_iterations, 0);
  }
  if (how == Recentring::kRepeatFailed) {
    EXPECT_TRUE(std::any_of(r.fit.warnings.begin(), r.fit.warnings.end(), [](const std::string& w) {
      return w.find("repeat from the estimate") != std::string::npos;
    }));
  }
  Parameters far_start = truth;
  far_start[kBv] *= 3;
  o.init = InitKind::kParams;
  const IdentifyResult user = Identify(train, {}, far_start, ParameterSpec::Default(), o);
  ASSERT_TRUE(user.ok) << user.message;
  EXPECT_EQ(user.fit.solver.recentring, Recentring::kNone);
  EXPECT_EQ(user.fit.solver.recentring_iterations, 0);
}

// The analysis is in units of the estimate (fit.h "Uncertainty"), so two
// starts that end at the same optimum give the same verdicts and errors:
// before, with the start as the unit, a start 100 x off made its relative
// error 100 x off (at one optimum of 20 s angles-only logs, from two far
// computed starts: 24 constants "not determined" from one, 5 from the other;
// docs/identify.md "Uncertainty and identifiability").
TEST(Fit, TheAnalysisDoesNotDependOnTheStart) {
  const Parameters truth = Truth();
  // 8 s logs in every build: on the sanitizer build's usual 4 s the two
  // starts stop at different points of a weakly pinned valley (standard
  // errors 3-5x apart), which is not the question here.
  const Log a = MakeLog(truth, ExcitationType::kMultisine, 1, 8.0, 0.001);
  const Log b = MakeLog(truth, ExcitationType::kPrbs, 2, 8.0, 0.001);
  const std::vector<FitLog> logs = {{"ms", &a}, {"prbs", &b}};
  FitOptions o;
  o.num_threads = 2;
  const FitResult near = FitParameters(logs, truth, ParameterSpec::Default(), o);
  Parameters far_start = truth;
  far_start[kBv] *= 3;
  far_start[kFh] /= 3;
  far_start[kKg] /= 3;
  const FitResult far = FitParameters(logs, far_start, ParameterSpec::Default(), o);
  ASSERT_TRUE(near.ok()) << near.message;
  ASSERT_TRUE(far.ok()) << far.message;
  EXPECT_EQ(near.unidentifiable, far.unidentifiable);
  for (size_t q = 0; q < near.free.size(); ++q) {
    const int i = near.free[q];
    const std::string name = ParameterTable()[i].name;
    ASSERT_EQ(far.free[q], i);
    // The same optimum: estimates and standard errors agree closely.
    if (!near.IsIdentifiable(i)) continue;
    EXPECT_NEAR(far.estimate[i], near.estimate[i], 0.05 * near.std_error[q]) << name;
    EXPECT_NEAR(far.std_error[q] / near.std_error[q], 1.0, 0.02) << name;
    // A positive constant's relative error is its standard error over its
    // estimate (the two come from two computations of the covariance, which
    // agree to ~1e-5 here; the start as the unit would be 3x off).
    if (near.log_scale[i]) {
      for (const FitResult* f : {&near, &far}) {
        EXPECT_NEAR(f->relative_std_error[q] * f->estimate[i] / f->std_error[q], 1.0, 1e-3) << name;
      }
    }
  }
}

// The guess of an unlogged rotor speed from its own equation stays finite and
// follows the steady speed when the start's rotor settles far faster than a
// sample (a far start's tiny tail inertia: 1e-4 x, time constant ~0.1 ms).
// RK4 with 4 fixed substeps had overflowed to NaN there, and the fit failed
// with Ceres' "invalid value" before its first iteration.
TEST(GuessStates, AStiffRotorFollowsItsSteadySpeed) {
  const Parameters truth = Truth();
  const Log log = MakeLog(truth, ExcitationType::kPrbs, 3, 4.0, 0.0, "alpha_v,alpha_h");
  Parameters p = truth;
  p.a6 *= 1e-4;
  p.kth *= 1e-4;
  const std::vector<StateVector> stiff = GuessStates(log, p);
  const std::vector<StateVector> normal = GuessStates(log, truth);
  ASSERT_EQ(stiff.size(), log.size());
  double max_lag = 0, max_speed = 0;
  for (size_t k = 1; k < log.size(); ++k) {
    ASSERT_TRUE(stiff[k].allFinite()) << "sample " << k;
    ASSERT_TRUE(normal[k].allFinite()) << "sample " << k;
    // Settled: the speed at sample k is the steady speed of the input held since k - 1.
    const double tau = log.u[k - 1](1);
    const double ss = (tau >= 0 ? 1 : -1) *
                      (-p.Btr + std::sqrt(p.Btr * p.Btr + 4 * p.kth * std::abs(tau))) / (2 * p.kth);
    max_lag = std::max(max_lag, std::abs(stiff[k](kOmegaT) - ss));
    max_speed = std::max(max_speed, std::abs(ss));
  }
  EXPECT_GT(max_speed, 0);
  EXPECT_LT(max_lag, 1e-6 * max_speed);
}

// A constant the logs do not hold up collapses toward 0 in the fit's log
// coordinates (a4 here: one multisine log from Table I, a4 cos^2 + a5
// determined, a4 alone not). In units of its tiny estimate its direction would
// turn numerically null and make every parameter with a component in it
// "not determined" (measured on this log with a4's unit 1e-3 x its start: a3,
// ktt, Cc and kg flagged besides a2, a4, a5, and a pseudo-inverse
// covariance); it keeps its start as the unit.
TEST(Fit, ACollapsedConstantKeepsItsStartAsTheAnalysisUnit) {
  const Parameters truth = Truth();
  const Log a = MakeLog(truth, ExcitationType::kMultisine, 3, 60.0, 0.001);
  FitOptions o;
  o.num_threads = 2;
  const Parameters start = NominalParameters();
  const FitResult r = FitParameters({{"ms", &a}}, start, ParameterSpec::Default(), o);
  ASSERT_TRUE(r.ok()) << r.message;
  int collapsed = 0;
  for (size_t q = 0; q < r.free.size(); ++q) {
    const int i = r.free[q];
    if (!r.log_scale[i]) {
      EXPECT_EQ(r.analysis_scale[i], r.scale[i]) << ParameterTable()[i].name;
    } else if (r.estimate[i] < kCollapsedFraction * start[i]) {
      ++collapsed;
      EXPECT_EQ(r.analysis_scale[i], start[i]) << ParameterTable()[i].name;
      EXPECT_FALSE(r.IsIdentifiable(i)) << ParameterTable()[i].name;
    } else {
      EXPECT_EQ(r.analysis_scale[i], r.estimate[i]) << ParameterTable()[i].name;
    }
  }
  std::cout << "collapsed: " << collapsed << ", covariance " << r.covariance_info.algorithm
            << ", not determined:";
  for (int i : r.unidentifiable) std::cout << " " << ParameterTable()[i].name;
  std::cout << "\n";
  EXPECT_GE(collapsed, 1);
  EXPECT_EQ(r.covariance_info.algorithm, "SPARSE_QR");
}

// The warm-start overload: from a converged fit's estimate and its segment
// states and encoder offsets the fit starts at that fit's optimum; a log the
// earlier fit does not name is guessed from the logs as before.
TEST(Fit, AWarmStartFromAConvergedFitStartsAtItsOptimum) {
  const Parameters truth = Truth();
  const double seconds = 6.0;  // 0.6 s in Release: the same logs under the sanitizers
  Log a = MakeLog(truth, ExcitationType::kMultisine, 1, seconds, 0.001);
  Log b = MakeLog(truth, ExcitationType::kPrbs, 2, seconds, 0.001);
  for (Log* l : {&a, &b}) {
    for (StateVector& x : l->x) x(kAlphaV) += 0.05;  // an encoder zero the fit must find
  }
  FitOptions o;
  o.num_threads = 2;
  o.fit_offsets = ParseOffsetChannels("alpha_v");
  const std::vector<FitLog> logs = {{"a", &a}, {"b", &b}};
  const FitResult first = FitParameters(logs, NominalParameters(), ParameterSpec::Default(), o);
  ASSERT_TRUE(first.ok()) << first.message;
  ASSERT_TRUE(first.logs[0].offset_fitted[kAlphaV]);
  // (On 6 s logs the pitch offset trades against the gravity terms b1, b2:
  // its value is not the point here, only that it is carried over.)
  EXPECT_GT(std::abs(first.logs[0].offset[kAlphaV]), 1e-3);

  const FitResult warm =
      FitParameters(logs, first.estimate, ParameterSpec::Default(), o, first.logs);
  ASSERT_TRUE(warm.ok()) << warm.message;
  // The same problem at the same point: the same cost, to rounding.
  EXPECT_NEAR(warm.solver.initial_cost, first.solver.final_cost, 1e-9 * first.solver.final_cost);
  EXPECT_LE(warm.solver.final_cost, first.solver.final_cost * (1 + 1e-9));
  // The first fit's statistical stop leaves a little to gain; the warm fit
  // goes on from there rather than starting over.
  EXPECT_LT(warm.solver.iterations, first.solver.iterations);

  // States guessed from the logs (no earlier fit, or one whose logs are
  // named otherwise) start far above the optimum.
  const FitResult cold = FitParameters(logs, first.estimate, ParameterSpec::Default(), o);
  std::vector<LogEstimate> renamed = first.logs;
  for (LogEstimate& le : renamed) le.name += "_other";
  const FitResult unmatched =
      FitParameters(logs, first.estimate, ParameterSpec::Default(), o, renamed);
  EXPECT_GT(cold.solver.initial_cost, 2 * first.solver.final_cost);
  EXPECT_EQ(unmatched.solver.initial_cost, cold.solver.initial_cost);
}

// The same fit twice gives the same numbers to the last bit: on 1 thread, and
// on 2 with sparse_normal_cholesky (Ceres' threaded Schur elimination sums in
// the order its threads finish). Between the two, other allocations move the
// heap: Ceres orders the blocks of an elimination group by address, so a fit
// whose logs' blocks lay in separate buffers differed in the last digits.
TEST(Fit, TheSameFitTwiceGivesTheSameNumbers) {
  const Parameters truth = Truth();
  Log a = MakeLog(truth, ExcitationType::kMultisine, 1, 6.0, 0.001);
  Log b = MakeLog(truth, ExcitationType::kPrbs, 2, 6.0, 0.001);
  for (Log* l : {&a, &b}) {
    for (StateVector& x : l->x) x(kAlphaV) += 0.05;
  }
  const std::vector<FitLog> logs = {{"a", &a}, {"b", &b}};
  const Parameters start = NominalParameters();
  for (const auto& [solver, threads] :
       {std::pair{LinearSolver::kSparseSchur, 1}, std::pair{LinearSolver::kSparseNormalCholesky, 2}}) {
    FitOptions o;
    o.num_threads = threads;
    o.linear_solver = solver;
    o.fit_offsets = ParseOffsetChannels("alpha_v");
    const FitResult first = FitParameters(logs, start, ParameterSpec::Default(), o);
    std::vector<std::vector<double>> churn;
    for (size_t k = 1; k <= 64; ++k) churn.emplace_back(k * 97, 1.0);
    const FitResult again = FitParameters(logs, start, ParameterSpec::Default(), o);
    ASSERT_TRUE(first.ok() && again.ok()) << first.message << again.message;
    const std::string what = LinearSolverName(solver) + std::string(", threads ") +
                             std::to_string(threads);
    EXPECT_EQ(first.solver.iterations, again.solver.iterations) << what;
    EXPECT_EQ(first.solver.final_cost, again.solver.final_cost) << what;
    for (int i : first.free) {
      EXPECT_EQ(first.estimate[i], again.estimate[i]) << what << " " << ParameterTable()[i].name;
    }
    for (size_t l = 0; l < logs.size(); ++l) {
      EXPECT_EQ(first.logs[l].offset[kAlphaV], again.logs[l].offset[kAlphaV]) << what;
    }
  }
}

// ---------------------------------------------------------------------------
// Covariance against the spread of estimates over noise realisations.

TEST(Fit, CovarianceMatchesTheMonteCarloSpread) {
  const Parameters truth = Truth();
  ParameterSpec spec = ParameterSpec::Default();
  SetFreeList("--free", "a1,b1,b2,kfv,Bv,Cc,ah0,Bh", &spec);
  constexpr int kSeeds = 12;
  const std::vector<int> free = spec.FreeIndices();
  const int n = static_cast<int>(free.size());
  Eigen::MatrixXd est(kSeeds, n), se(kSeeds, n);
  for (int k = 0; k < kSeeds; ++k) {
    const Log log = MakeLog(truth, ExcitationType::kPrbs, 100 + k, 10.0, 0.003);
    FitOptions o;
    o.num_threads = 2;
    const FitResult r = FitParameters({{"mc", &log}}, truth, spec, o);
    ASSERT_TRUE(r.ok()) << r.message;
    ASSERT_TRUE(r.unidentifiable.empty());
    for (int a = 0; a < n; ++a) {
      est(k, a) = r.estimate[free[a]];
      se(k, a) = r.std_error[a];
    }
  }
  double z2 = 0;
  for (int a = 0; a < n; ++a) {
    const double mean = est.col(a).mean();
    const double spread =
        std::sqrt((est.col(a).array() - mean).square().sum() / (kSeeds - 1));
    const double predicted = se.col(a).mean();
    // 12 draws: the sample std is within a factor 2 of the truth with
    // probability > 99.9 %.
    EXPECT_GT(spread / predicted, 0.5) << ParameterTable()[free[a]].name;
    EXPECT_LT(spread / predicted, 2.0) << ParameterTable()[free[a]].name;
    z2 += ((est.col(a).array() - truth[free[a]]) / se.col(a).array()).square().sum();
  }
  // Pooled: mean z^2 over all parameters and seeds is ~1 (sd ~0.15 here).
  EXPECT_NEAR(z2 / (kSeeds * n), 1.0, 0.5);
}

// Outliers (2 % of the pitch samples off by 50 sigma): least squares is pulled
// away, the per-sample Huber loss is not.
TEST(Fit, RobustLossResistsOutliers) {
  const Parameters truth = Truth();
  ParameterSpec spec = ParameterSpec::Default();
  SetFreeList("--free", "a1,b1,b2,kfv,Bv,Fv", &spec);
  Log log = MakeLog(truth, ExcitationType::kPrbs, 21, 10.0, 0.001);
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<size_t> pick(0, log.size() - 1);
  for (int n = 0; n < 20; ++n) log.x[pick(rng)](kAlphaV) += (n % 2 ? 0.05 : -0.05);
  FitOptions o;
  o.num_threads = 2;
  for (int c = 0; c < kNx; ++c) o.noise_sigma[c] = 1e-3 * NoiseScale(c);
  // The fixed parameters at the truth, the free ones started 20 % off.
  Parameters start = truth;
  for (int i : spec.FreeIndices()) start[i] *= 1.2;
  const FitResult plain = FitParameters({{"outliers", &log}}, start, spec, o);
  o.loss = LossType::kHuber;
  o.loss_scale = 3.0;
  const FitResult robust = FitParameters({{"outliers", &log}}, start, spec, o);
  ASSERT_TRUE(robust.ok()) << robust.message;
  ASSERT_TRUE(plain.ok()) << plain.message;
  ASSERT_TRUE(robust.unidentifiable.empty());
  // Errors in units of the robust fit's standard errors.
  double worst_robust = 0, worst_plain = 0;
  for (size_t q = 0; q < robust.free.size(); ++q) {
    const int i = robust.free[q];
    worst_robust = std::max(worst_robust, std::abs(robust.estimate[i] - truth[i]) / robust.std_error[q]);
    worst_plain = std::max(worst_plain, std::abs(plain.estimate[i] - truth[i]) / robust.std_error[q]);
  }
  EXPECT_LE(worst_robust, 3.0);
  EXPECT_GT(worst_plain, 3.0);  // least squares is pulled away by the outliers
}

// ---------------------------------------------------------------------------
// Bad input

class FitBadInput : public ::testing::Test {
 protected:
  void SetUp() override { log_ = MakeLog(Truth(), ExcitationType::kPrbs, 9, 4.0, 0.001); }
  FitResult Fit(const Log& log, const FitOptions& o = FitOptions(),
                const ParameterSpec& spec = ParameterSpec::Default()) {
    return FitParameters({{"bad", &log}}, NominalParameters(), spec, o);
  }
  Log log_;
};

TEST_F(FitBadInput, LogShorterThanASegment) {
  FitOptions o;
  o.segment_seconds = 5.0;
  try {
    Fit(log_, o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("shorter than one shooting segment"), std::string::npos)
        << e.what();
  }
}

TEST_F(FitBadInput, ConstantInputs) {
  Log flat = log_;
  for (auto& u : flat.u) u = flat.u.front();
  EXPECT_THROW(Fit(flat), InputError);
  // Only the tail input constant: a warning naming the tail rotor's parameters.
  Log tail = log_;
  for (auto& u : tail.u) u(kTauT) = tail.u.front()(kTauT);
  FitOptions o;
  o.max_iterations = 3;
  const FitResult r = Fit(tail, o);
  bool warned = false;
  for (const std::string& w : r.warnings) {
    warned = warned || (w.find("tau_t is constant") != std::string::npos &&
                        w.find("kfh") != std::string::npos);
  }
  EXPECT_TRUE(warned);
}

TEST_F(FitBadInput, MissingChannels) {
  Log no_yaw = log_;
  no_yaw.measured[kAlphaH] = false;
  EXPECT_THROW(Fit(no_yaw), InputError);  // an output measured in no log
  FitOptions o;
  o.use_channel = ParseStateColumns("alpha_v,alpha_h,omega_m");
  o.channels_explicit = true;
  Log angles = log_;
  angles.measured = ParseStateColumns("alpha_v,alpha_h");
  EXPECT_THROW(Fit(angles, o), InputError);  // --channels omega_m: in no log
  FitOptions noise;
  noise.noise_sigma[kOmegaT] = 0.1;
  EXPECT_THROW(Fit(angles, noise), InputError);  // --noise for a channel no log has
}

TEST_F(FitBadInput, StartOutsideTheBounds) {
  ParameterSpec spec = ParameterSpec::Default();
  ApplyBound("a1=0.04:0.05", &spec);
  EXPECT_THROW(Fit(log_, FitOptions(), spec), InputError);
  EXPECT_THROW(ApplyBound("a1=-1:1", &spec), InputError);   // widens the domain
  EXPECT_THROW(ApplyBound("a1=0.05:0.04", &spec), InputError);
  EXPECT_THROW(ApplyBound("zz=0:1", &spec), InputError);
  EXPECT_THROW(SetFreeList("--free", "a1,eps_f", &spec), InputError);
  EXPECT_THROW(SetFixList("--fix", "a1,nope", &spec), InputError);
  ParameterSpec none = ParameterSpec::Default();
  SetFixList("--fix", "a1,a2,a3,a4,a5,a6,a7,b1,b2,kfv,kfh,ktv,ktm,kth,ktt,Bv,Bh,Fv,Fh,Bmr,Btr,Cc,"
             "ah0,kg", &none);
  EXPECT_THROW(Fit(log_, FitOptions(), none), InputError);  // nothing free
}

TEST_F(FitBadInput, IterationLimitIsAFailedFit) {
  FitOptions o;
  o.max_iterations = 2;
  const FitResult r = Fit(log_, o);
  EXPECT_EQ(r.status, FitStatus::kIterationLimit);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.message.find("iteration limit"), std::string::npos);
  // Nothing that looks like a result: no covariance was computed.
  EXPECT_FALSE(r.covariance_info.ok);
  for (double se : r.std_error) EXPECT_TRUE(std::isnan(se));
}

}  // namespace
}  // namespace fit_test
}  // namespace trms
