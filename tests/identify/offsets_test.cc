// Tests of the per-log encoder offsets (offsets.h, `fit_offsets`): exact
// Jacobians of the wrapped cost, recovery of known pitch offsets on synthetic
// logs of the example model, the bias without them, the yaw offsets'
// identifiability, bad input.
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "closed_loop_log.h"
#include "test_util.h"
#include "trms/errors.h"
#include "trms/experiment.h"
#include "trms/fit.h"
#include "trms/offsets.h"

namespace trms {
namespace offsets_test {
namespace {

using testing::SourcePath;

Parameters Truth() { return LoadParameters(SourcePath("data/params/true_example.yaml")); }

// A short PRBS experiment around the hover of `p` (CVODE), every channel
// measured with noise 0.001 x NoiseScale, `offset` added to the logged pitch.
Log MakeLog(const Parameters& p, uint64_t seed, double duration, double offset_v,
            double offset_h = 0) {
  const Equilibrium hover = ComputeEquilibrium(p, 0, 0);
  EXPECT_TRUE(hover.converged);
  ExcitationOptions eo;
  eo.type = ExcitationType::kPrbs;
  eo.duration = duration;
  eo.seed = seed;
  const Log inputs = InputsFromExcitation(MakeExcitation(hover.u, eo));
  ExperimentOptions xo;
  xo.simulator.rtol = 1e-9;
  xo.simulator.atol = 1e-11;
  xo.noise_sigma = 0.001;
  xo.noise_seed = seed;
  Log log = SimulateExperiment(p, hover.x, inputs, xo);
  for (StateVector& x : log.x) {
    x(kAlphaV) += offset_v;
    x(kAlphaH) += offset_h;
  }
  log.source = "offset_" + std::to_string(seed);
  return log;
}

// The wrapped cost against ShootingSegmentCost on the log shifted by the
// offsets (y - o): the same residuals and state/parameter Jacobians (the loss
// applied outside the Jet by its exact derivative), and the offsets' Jacobian
// against a central difference.
TEST(OffsetSegmentCost, MatchesTheShiftedLogAndFiniteDifferences) {
  const Parameters truth = Truth();
  const Log log = MakeLog(truth, 5, 2.0, 0.05);
  const std::array<double, 2> offsets = {0.03, -0.01};
  Log shifted = log;
  for (StateVector& x : shifted.x) {
    x(kAlphaV) -= offsets[0];
    x(kAlphaH) -= offsets[1];
  }
  for (LossType loss : {LossType::kNone, LossType::kHuber, LossType::kCauchy}) {
    for (bool continuity : {true, false}) {
      SegmentData d;
      d.log = &log;
      d.k_begin = 40;
      d.k_end = 70;
      d.measure_last = !continuity;
      d.continuity = continuity;
      for (int ch : {kAlphaV, kAlphaH, kOmegaM}) {
        d.channels[d.num_channels++] = ch;
        d.inv_sigma[ch] = 1.0 / (1e-3 * NoiseScale(ch));
      }
      for (int i = 0; i < kNx; ++i) d.inv_sigma_continuity[i] = 1.0 / (1e-5 * NoiseScale(i));
      d.loss = loss;
      d.loss_scale = 1.0;
      std::array<double, kNumParameters> theta{};
      for (int i = 0; i < kNumParameters; ++i) {
        d.scale[i] = std::abs(truth[i]) > 0 ? std::abs(truth[i]) : 1.0;
        theta[i] = truth[i] / d.scale[i] * 1.05;
      }
      d.block_size = kNumParameters;
      d.constant = truth;
      const OffsetSegmentCost cost(d, {kAlphaV, kAlphaH});
      SegmentData ds = d;
      ds.log = &shifted;
      const ShootingSegmentCost plain(ds);
      std::array<double, kNx> s{}, s_next{};
      for (int i = 0; i < kNx; ++i) {
        s[i] = log.x[d.k_begin](i) * 1.02;
        s_next[i] = log.x[d.k_end](i) * 0.98;
      }
      std::array<double, 2> o = offsets;
      std::vector<const double*> params = {s.data(), theta.data()};
      if (continuity) params.push_back(s_next.data());
      const int nb = static_cast<int>(params.size());
      params.push_back(o.data());
      const int m = cost.num_residuals();
      ASSERT_EQ(m, plain.num_residuals());
      std::vector<std::vector<double>> J(nb + 1), Jp(nb);
      std::vector<double*> jac(nb + 1), jacp(nb);
      for (int b = 0; b <= nb; ++b) {
        J[b].assign(static_cast<size_t>(m) * cost.parameter_block_sizes()[b], 0.0);
        jac[b] = J[b].data();
        if (b < nb) {
          Jp[b].assign(J[b].size(), 0.0);
          jacp[b] = Jp[b].data();
        }
      }
      std::vector<double> r(m), rp(m);
      ASSERT_TRUE(cost.Evaluate(params.data(), r.data(), jac.data()));
      ASSERT_TRUE(plain.Evaluate(params.data(), rp.data(), jacp.data()));
      const std::string what = std::string(LossTypeName(loss)) + (continuity ? " +cont" : "");
      for (int k = 0; k < m; ++k) EXPECT_NEAR(r[k], rp[k], 1e-9 * (1 + std::abs(rp[k]))) << what;
      for (int b = 0; b < nb; ++b) {
        for (size_t e = 0; e < J[b].size(); ++e) {
          ASSERT_NEAR(J[b][e], Jp[b][e], 1e-7 * (1 + std::abs(Jp[b][e]))) << what << " block " << b;
        }
      }
      // d r / d o by central differences (o enters linearly inside the loss).
      for (int q = 0; q < 2; ++q) {
        const double h = 1e-7;
        std::vector<double> up(m), down(m);
        o[q] = offsets[q] + h;
        ASSERT_TRUE(cost.Evaluate(params.data(), up.data(), nullptr));
        o[q] = offsets[q] - h;
        ASSERT_TRUE(cost.Evaluate(params.data(), down.data(), nullptr));
        o[q] = offsets[q];
        for (int k = 0; k < m; ++k) {
          const double fd = (up[k] - down[k]) / (2 * h);
          EXPECT_NEAR(J[nb][static_cast<size_t>(k) * 2 + q], fd, 1e-4 * (1 + std::abs(fd)))
              << what << " row " << k << " offset " << q;
        }
      }
    }
  }
}

TEST(FitOffsets, ParsesTheChannelsAndRejectsOthers) {
  const std::array<bool, kNx> both = ParseOffsetChannels("alpha_v,alpha_h");
  EXPECT_TRUE(both[kAlphaV]);
  EXPECT_TRUE(both[kAlphaH]);
  for (const char* bad : {"alpha_v,pitch", "omega_m", "dalpha_v", ""}) {
    try {
      ParseOffsetChannels(bad);
      FAIL() << "expected InputError for '" << bad << "'";
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("`fit_offsets`"), std::string::npos) << m;
      EXPECT_NE(m.find(std::string("'") + bad + "'"), std::string::npos) << m;
    }
  }
}

class FitOffsetsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const Parameters truth = Truth();
    a_ = new Log(MakeLog(truth, 11, 5.0, +0.05));
    b_ = new Log(MakeLog(truth, 12, 5.0, -0.03));
  }
  static void TearDownTestSuite() {
    delete a_;
    delete b_;
  }
  static FitResult Fit(const std::string& offsets, const ParameterSpec& spec = ParameterSpec::Default()) {
    FitOptions o;
    o.num_threads = 2;
    if (!offsets.empty()) o.fit_offsets = ParseOffsetChannels(offsets);
    return FitParameters({{"a.csv", a_}, {"b.csv", b_}}, Truth(), spec, o);
  }
  static Log* a_;
  static Log* b_;
};
Log* FitOffsetsTest::a_ = nullptr;
Log* FitOffsetsTest::b_ = nullptr;

TEST_F(FitOffsetsTest, PitchOffsetsAreRecoveredWithinThreeSigma) {
  const FitResult r = Fit("alpha_v");
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(r.residual_variance, 1.0, 0.1);
  ASSERT_EQ(r.logs.size(), 2u);
  const double truth_offset[2] = {0.05, -0.03};
  for (int l = 0; l < 2; ++l) {
    const LogEstimate& le = r.logs[l];
    ASSERT_TRUE(le.offset_fitted[kAlphaV]);
    EXPECT_FALSE(le.offset_fitted[kAlphaH]);
    ASSERT_TRUE(le.offset_determined[kAlphaV]) << le.name;
    const double se = le.offset_std_error[kAlphaV];
    ASSERT_TRUE(std::isfinite(se) && se > 0);
    std::printf("[ offsets ] %s: alpha_v offset %.6f +- %.2g (truth %+.2f)\n", le.name.c_str(),
                le.offset[kAlphaV], se, truth_offset[l]);
    EXPECT_LE(std::abs(le.offset[kAlphaV] - truth_offset[l]), 3 * se) << le.name;
    // The fitted initial state follows the logged pitch minus the fitted offset.
    const Log& log = l == 0 ? *a_ : *b_;
    EXPECT_NEAR(le.x0(kAlphaV), log.x[0](kAlphaV) - le.offset[kAlphaV], 0.005) << le.name;
  }
  const Parameters truth = Truth();
  int checked = 0;
  for (size_t q = 0; q < r.free.size(); ++q) {
    const int i = r.free[q];
    if (!r.IsIdentifiable(i)) continue;
    ASSERT_TRUE(std::isfinite(r.std_error[q])) << ParameterTable()[i].name;
    EXPECT_LE(std::abs(r.estimate[i] - truth[i]), 3 * r.std_error[q])
        << ParameterTable()[i].name << ": " << r.estimate[i] << " vs " << truth[i] << " +- "
        << r.std_error[q];
    ++checked;
  }
  EXPECT_GE(checked, 20);
  EXPECT_EQ(r.covariance_info.algorithm, "REDUCED_INFORMATION");
  // The output errors exclude the offset: their mean over the log is at the noise level.
  double mean = 0;
  for (const StateVector& e : r.logs[0].residuals) mean += e(kAlphaV);
  mean /= static_cast<double>(r.logs[0].residuals.size());
  EXPECT_LT(std::abs(mean), 1e-3);
}

TEST_F(FitOffsetsTest, WithoutOffsetsTheFitIsBiased) {
  const FitResult r = Fit("");
  // The same logs without `fit_offsets`: the constant pitch error cannot be
  // explained by the constants.
  const Parameters truth = Truth();
  double worst = 0;
  std::string worst_name;
  if (r.ok()) {
    for (size_t q = 0; q < r.free.size(); ++q) {
      const int i = r.free[q];
      if (!r.IsIdentifiable(i) || !std::isfinite(r.std_error[q])) continue;
      const double z = std::abs(r.estimate[i] - truth[i]) / r.std_error[q];
      if (z > worst) {
        worst = z;
        worst_name = ParameterTable()[i].name;
      }
    }
  }
  std::printf("[ offsets ] without --fit-offsets: status %s, s^2 %.3g, worst bias %.1f sigma (%s)\n",
              FitStatusName(r.status), r.residual_variance, worst, worst_name.c_str());
  // Measured: the fit fails, its residuals ~100 times the noise (s^2 ~ 1e4).
  EXPECT_FALSE(r.ok());
  EXPECT_GT(r.residual_variance, 100);
}

TEST_F(FitOffsetsTest, YawOffsetsTradeAgainstAh0) {
  // ah0 free (the default): o_h + d on every log and ah0 - d leave every
  // residual unchanged: the yaw offsets are not determined, and neither is ah0.
  const FitResult r = Fit("alpha_v,alpha_h");
  ASSERT_TRUE(r.ok()) << r.message;
  for (const LogEstimate& le : r.logs) {
    ASSERT_TRUE(le.offset_fitted[kAlphaH]);
    EXPECT_FALSE(le.offset_determined[kAlphaH]) << le.name;
    EXPECT_TRUE(std::isnan(le.offset_std_error[kAlphaH]));
    EXPECT_TRUE(le.offset_determined[kAlphaV]) << le.name;
  }
  EXPECT_FALSE(r.IsIdentifiable(kAh0));
  // ah0 fixed at its true value: the cable Cc (alpha_h - ah0) pins the yaw.
  ParameterSpec spec = ParameterSpec::Default();
  spec.free[kAh0] = false;
  const FitResult f = Fit("alpha_v,alpha_h", spec);
  ASSERT_TRUE(f.ok()) << f.message;
  for (const LogEstimate& le : f.logs) {
    std::printf("[ offsets ] ah0 fixed: %s alpha_h offset %.6f +- %.3g (truth 0)\n",
                le.name.c_str(), le.offset[kAlphaH], le.offset_std_error[kAlphaH]);
    if (le.offset_determined[kAlphaH]) {
      EXPECT_LE(std::abs(le.offset[kAlphaH]), 3 * le.offset_std_error[kAlphaH]) << le.name;
    }
  }
}

// A held-out log's own encoder zero (EstimateInitialState with fit_offsets):
// fitted with x0 on the first window, the parameters fixed at the truth; the
// pitch offset within 3 sigma, the state in the true (offset-free) frame;
// without fit_offsets nothing is fitted and x0 is off.
TEST(HeldOutOffsets, TheInitialStateFitRecoversAPitchOffset) {
  const Parameters truth = Truth();
  const Log log = MakeLog(truth, 7, 4.0, 0.04);
  const Log clean = MakeLog(truth, 7, 4.0, 0.0);
  FitOptions o;
  o.noise_sigma = {1e-3, 1e-3, 1e-2, 1e-2, 1e-1, 1e-1};
  o.fit_offsets = ParseOffsetChannels("alpha_v");
  const InitialStateEstimate e = EstimateInitialState(log, truth, 2.0, o);
  ASSERT_TRUE(e.ok) << e.message;
  ASSERT_TRUE(e.offset_fitted[kAlphaV]);
  EXPECT_FALSE(e.offset_fitted[kAlphaH]);
  const double se = e.offset_std_error[kAlphaV];
  ASSERT_TRUE(std::isfinite(se) && se > 0 && se < 0.01) << se;
  std::printf("[ offsets ] held-out alpha_v offset %.6f +- %.2g (truth +0.04)\n",
              e.offset[kAlphaV], se);
  EXPECT_LE(std::abs(e.offset[kAlphaV] - 0.04), 3 * se);
  EXPECT_NEAR(e.x0(kAlphaV), clean.x[0](kAlphaV), 3 * se + 3e-3);

  o.fit_offsets = {};
  const InitialStateEstimate plain = EstimateInitialState(log, truth, 2.0, o);
  ASSERT_TRUE(plain.ok) << plain.message;
  for (int c = 0; c < kNx; ++c) EXPECT_FALSE(plain.offset_fitted[c]);
  EXPECT_GT(std::abs(plain.x0(kAlphaV) - clean.x[0](kAlphaV)), 0.005);  // measured 0.0136
}

// An angles-only held-out log of an open-loop-unstable rig in closed loop,
// with its own encoder zero on both angles. Without rates or rotor speeds
// a first window alone does not pin the zero (a yaw offset trades against
// the tail rotor's start: 0.11 rad off on the 40 s logs of docs/identify.md);
// the 2 s windows over the whole log, with a state each, do.
TEST(HeldOutOffsets, AnAnglesOnlyLogsZeroComesFromTheWholeLog) {
  const Parameters truth = testing::WithActuator(testing::UnstableRig(), 0.018, 0.0036);
  Log log =
      testing::ClosedLoopLog(truth, ExcitationType::kPrbs, 3, 40.0, 0.001, "alpha_v,alpha_h");
  const double zero[2] = {0.011, 0.044};
  for (StateVector& x : log.x) {
    for (int c = 0; c < 2; ++c) x(c) += zero[c];
  }
  FitOptions o;
  o.noise_sigma = {1e-3, 1e-3, 1e-2, 1e-2, 1e-1, 1e-1};
  o.fit_offsets = ParseOffsetChannels("alpha_v,alpha_h");
  const InitialStateEstimate e = EstimateInitialState(log, truth, 2.0, o);
  ASSERT_TRUE(e.ok) << e.message;
  EXPECT_EQ(e.num_windows, 20);
  for (int c = 0; c < 2; ++c) {
    ASSERT_TRUE(e.offset_fitted[c]);
    const double se = e.offset_std_error[c];
    std::printf("[ offsets ] angles-only held-out %s offset %.5f +- %.2g (truth %.3f)\n",
                StateName(c), e.offset[c], se, zero[c]);
    ASSERT_TRUE(std::isfinite(se) && se > 0 && se < 0.005) << se;
    EXPECT_LE(std::abs(e.offset[c] - zero[c]), 3 * se) << StateName(c);
  }
}

TEST(FitOffsets, OnlyEncoderAnglesAreValidOptions) {
  FitOptions o;
  o.fit_offsets[kOmegaM] = true;  // not an encoder angle
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("`fit_offsets`"), std::string::npos) << why;
}

}  // namespace
}  // namespace offsets_test
}  // namespace trms
