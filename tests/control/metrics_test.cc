// Tests of the tracking metrics and summaries (control/include/trms/metrics.h)
// against values computed by hand on synthetic signals. Sampling h = 0.125 s
// (exact in binary) over [0, 10] s: N = 81 samples, 80 hold intervals.
#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "trms/metrics.h"

namespace trms {
namespace metrics_test {
namespace {

constexpr double kH = 0.125;
constexpr int kSamples = 81;
constexpr double kPi = 3.14159265358979323846;
const double kNan = std::numeric_limits<double>::quiet_NaN();

Eigen::VectorXd Times(int n = kSamples, double h = kH) {
  Eigen::VectorXd t(n);
  for (int k = 0; k < n; ++k) t[k] = k * h;
  return t;
}

const Eigen::MatrixXd kNoInputs(kSamples, 0);
const Eigen::VectorXd kNoBounds(0);

TEST(MetricsTest, ConstantError) {
  const Eigen::VectorXd t = Times();
  const Eigen::MatrixXd e = Eigen::MatrixXd::Constant(kSamples, 1, -0.5);
  const WindowMetrics w = ComputeWindowMetrics(t, e, kNoInputs, kNoBounds, kNoBounds,
                                               -std::numeric_limits<double>::infinity());
  ASSERT_EQ(w.status, MetricsStatus::kOk) << w.message;
  EXPECT_EQ(w.num_samples, 81u);
  EXPECT_EQ(w.duration, 10.0);
  const ChannelMetrics& c = w.channels.at(0);
  EXPECT_DOUBLE_EQ(c.rmse, 0.5);
  EXPECT_DOUBLE_EQ(c.max_abs_error, 0.5);
  EXPECT_DOUBLE_EQ(c.iae, 0.5 * 10);         // |c| T
  EXPECT_DOUBLE_EQ(c.ise, 0.25 * 10);        // c^2 T
  EXPECT_DOUBLE_EQ(c.itae, 0.5 * 100 / 2);   // |c| T^2 / 2 (exact for a held signal)
}

TEST(MetricsTest, RampErrorUsesTheZeroOrderHoldSums) {
  // e_k = -t_k = -k h. With K = 80 intervals:
  //   IAE  = h^2 sum_{k=0}^{79} k          = h^2 * 3160            = 49.375
  //   ISE  = h^3 sum_{k=0}^{79} k^2        = h^3 * 167480          = 327.109375
  //   ITAE = sum t_k h (t_k + h/2) = ISE + (h/2) IAE = 327.109375 + 3.0859375 = 330.1953125
  //   RMSE = sqrt(h^2 sum_{k=0}^{80} k^2 / 81) = sqrt(173880 / (64 * 81)) = sqrt(33.5416...)
  // (the continuous integrals are 50, 333.33 and 333.33: the hold lags by h/2).
  const Eigen::VectorXd t = Times();
  Eigen::MatrixXd e(kSamples, 2);
  e.col(0) = -t;
  e.col(1) = Eigen::VectorXd::Zero(kSamples);
  const WindowMetrics w = ComputeWindowMetrics(t, e, kNoInputs, kNoBounds, kNoBounds,
                                               -std::numeric_limits<double>::infinity());
  ASSERT_EQ(w.status, MetricsStatus::kOk);
  ASSERT_EQ(w.channels.size(), 2u);
  const ChannelMetrics& c = w.channels[0];
  EXPECT_DOUBLE_EQ(c.iae, 49.375);
  EXPECT_DOUBLE_EQ(c.ise, 327.109375);
  EXPECT_DOUBLE_EQ(c.itae, 330.1953125);
  EXPECT_DOUBLE_EQ(c.rmse, std::sqrt(173880.0 / (64 * 81)));
  EXPECT_DOUBLE_EQ(c.max_abs_error, 10.0);
  EXPECT_EQ(w.channels[1].iae, 0.0);
  EXPECT_EQ(w.channels[1].rmse, 0.0);
}

TEST(MetricsTest, SineErrorMatchesItsKnownIntegrals) {
  // e = A sin(pi t) over T = 6 s (3 periods) with M = 600 intervals (h = 0.01).
  //   ISE: the held sum A^2 h sum sin^2(2 pi 3 k / M) = A^2 T / 2 exactly (discrete
  //     orthogonality).
  //   IAE: int |e| = A T 2/pi. |sin(pi t)| has kinks on samples (t = 0, 1, ..., 6);
  //     on each of the 6 smooth pieces the Euler-Maclaurin error of the left
  //     rectangle rule is (h/2)(g(a) - g(b)) + (h^2/12)(g'(b) - g'(a)) + O(h^4)
  //     = -A pi h^2 / 6, in total -A pi h^2.
  //   ITAE: int t |e| = (2A/pi) T^2 / 2 (whole periods of |sin|). The held sum is
  //     sum t_k g_k h + (h/2) IAE; the first term's Euler-Maclaurin error is
  //     (h^2/12) sum_j (-A pi (2j + 1)) = -3 A pi h^2.
  //   RMSE: sqrt(A^2 (M/2) / (M + 1)) (the M + 1 samples include t = T, where e = 0).
  const int M = 600;
  const double A = 0.3, T = 6, h = T / M;
  const Eigen::VectorXd t = Times(M + 1, h);
  Eigen::MatrixXd e(M + 1, 1);
  for (int k = 0; k <= M; ++k) e(k, 0) = A * std::sin(kPi * t[k]);
  const WindowMetrics w = ComputeWindowMetrics(t, e, Eigen::MatrixXd(M + 1, 0), kNoBounds,
                                               kNoBounds, 0.0);
  ASSERT_EQ(w.status, MetricsStatus::kOk);
  const ChannelMetrics& c = w.channels[0];
  const double iae_exact = A * T * 2 / kPi;
  const double iae_held = iae_exact - A * kPi * h * h;
  EXPECT_NEAR(c.ise, A * A * T / 2, 1e-13);
  EXPECT_NEAR(c.iae, iae_held, 5e-9);  // next term -A pi^3 h^4 / 60 = -1.6e-9
  EXPECT_NEAR(c.itae, (2 * A / kPi) * T * T / 2 - 3 * A * kPi * h * h + 0.5 * h * iae_held, 2e-8);
  EXPECT_NEAR(c.rmse, A * std::sqrt(0.5 * M / (M + 1)), 1e-14);
  EXPECT_NEAR(c.max_abs_error, A, 1e-15);  // samples at the peaks t = 0.5, 1.5, ...
}

TEST(MetricsTest, WindowStartingMidRunMeasuresTimeFromItsStart) {
  // e = 1 on [0, 5), 0.25 on [5, 10]; transient 5 s (sample 40).
  const Eigen::VectorXd t = Times();
  Eigen::MatrixXd e(kSamples, 1);
  for (int k = 0; k < kSamples; ++k) e(k, 0) = t[k] < 5 ? 1.0 : 0.25;
  const TrackingMetrics m =
      ComputeTrackingMetrics(t, e, kNoInputs, kNoBounds, kNoBounds, 5.0);
  ASSERT_EQ(m.whole_run.status, MetricsStatus::kOk);
  ASSERT_EQ(m.after_transient.status, MetricsStatus::kOk);
  const WindowMetrics& a = m.after_transient;
  EXPECT_EQ(a.first_sample, 40u);
  EXPECT_EQ(a.num_samples, 41u);
  EXPECT_EQ(a.t_begin, 5.0);
  EXPECT_EQ(a.duration, 5.0);
  EXPECT_DOUBLE_EQ(a.channels[0].iae, 0.25 * 5);
  EXPECT_DOUBLE_EQ(a.channels[0].ise, 0.0625 * 5);
  EXPECT_DOUBLE_EQ(a.channels[0].itae, 0.25 * 25 / 2);  // t from 5 s, not from 0
  EXPECT_DOUBLE_EQ(a.channels[0].rmse, 0.25);
  EXPECT_DOUBLE_EQ(a.channels[0].max_abs_error, 0.25);
  const WindowMetrics& w = m.whole_run;
  EXPECT_DOUBLE_EQ(w.channels[0].iae, 5 + 1.25);
  EXPECT_DOUBLE_EQ(w.channels[0].itae, 25.0 / 2 + 0.25 * (100.0 - 25.0) / 2);  // 21.875
  EXPECT_DOUBLE_EQ(w.channels[0].max_abs_error, 1.0);
  EXPECT_DOUBLE_EQ(w.channels[0].rmse, std::sqrt((40 * 1.0 + 41 * 0.0625) / 81));

  // A transient between samples: the window starts at the next sample.
  const WindowMetrics b = ComputeWindowMetrics(t, e, kNoInputs, kNoBounds, kNoBounds, 5.05);
  EXPECT_EQ(b.first_sample, 41u);
  EXPECT_EQ(b.t_begin, 5.125);
  EXPECT_DOUBLE_EQ(b.channels[0].iae, 0.25 * 4.875);
  EXPECT_DOUBLE_EQ(b.channels[0].itae, 0.25 * 4.875 * 4.875 / 2);

  // A window of one sample: zero integrals, sample statistics of that sample.
  const WindowMetrics one = ComputeWindowMetrics(t, e, kNoInputs, kNoBounds, kNoBounds, 10.0);
  ASSERT_EQ(one.status, MetricsStatus::kOk);
  EXPECT_EQ(one.num_samples, 1u);
  EXPECT_EQ(one.channels[0].iae, 0.0);
  EXPECT_EQ(one.channels[0].itae, 0.0);
  EXPECT_DOUBLE_EQ(one.channels[0].rmse, 0.25);
}

TEST(MetricsTest, TimeToleranceAbsorbsRoundingOfSampleTimes) {
  Eigen::VectorXd t = Times();
  t[40] = 5.0 - 1e-12;  // e.g. accumulated k * delta
  const Eigen::MatrixXd e = Eigen::MatrixXd::Ones(kSamples, 1);
  EXPECT_EQ(ComputeWindowMetrics(t, e, kNoInputs, kNoBounds, kNoBounds, 5.0).first_sample, 40u);
  MetricsOptions strict;
  strict.time_tolerance = 0;
  EXPECT_EQ(ComputeWindowMetrics(t, e, kNoInputs, kNoBounds, kNoBounds, 5.0, strict).first_sample,
            41u);
}

TEST(MetricsTest, ControlEffortAndShareOnBound) {
  // u0 = 2 N m throughout; u1 = 3 N m (its upper bound) on [0, 5), then -3 + 1e-12
  // (on the lower bound within the 1e-9 tolerance) for 8 samples, then 1 N m.
  const Eigen::VectorXd t = Times();
  Eigen::MatrixXd u(kSamples, 2);
  for (int k = 0; k < kSamples; ++k) {
    u(k, 0) = 2.0;
    u(k, 1) = k < 40 ? 3.0 : (k < 48 ? -3.0 + 1e-12 : 1.0);
  }
  Eigen::VectorXd lo(2), hi(2);
  lo << -3, -3;
  hi << 3, 3;
  const Eigen::MatrixXd e = Eigen::MatrixXd::Zero(kSamples, 1);
  const TrackingMetrics m = ComputeTrackingMetrics(t, e, u, lo, hi, 5.0);
  ASSERT_EQ(m.whole_run.inputs.size(), 2u);
  EXPECT_DOUBLE_EQ(m.whole_run.inputs[0].effort, 4.0 * 10);
  EXPECT_EQ(m.whole_run.inputs[0].samples_on_bound, 0u);
  EXPECT_EQ(m.whole_run.inputs[0].share_on_bound, 0.0);
  // effort: 9 * 5 + (3 - 1e-12)^2 * 1 + 1 * 4
  EXPECT_NEAR(m.whole_run.inputs[1].effort, 45 + 9 + 4, 1e-10);
  EXPECT_EQ(m.whole_run.inputs[1].samples_on_bound, 48u);
  EXPECT_DOUBLE_EQ(m.whole_run.inputs[1].share_on_bound, 48.0 / 81);
  EXPECT_EQ(m.after_transient.inputs[1].samples_on_bound, 8u);
  EXPECT_DOUBLE_EQ(m.after_transient.inputs[1].share_on_bound, 8.0 / 41);
  EXPECT_NEAR(m.after_transient.inputs[1].effort, 9 + 4, 1e-10);

  MetricsOptions tight;
  tight.bound_tolerance = 0;
  EXPECT_EQ(ComputeWindowMetrics(t, e, u, lo, hi, 0.0, tight).inputs[1].samples_on_bound, 40u);
}

TEST(MetricsTest, EmptyWindowIsAStatusWithAMessage) {
  const Eigen::VectorXd t = Times();
  const Eigen::MatrixXd e = Eigen::MatrixXd::Ones(kSamples, 2);
  const TrackingMetrics m = ComputeTrackingMetrics(t, e, kNoInputs, kNoBounds, kNoBounds, 20.0);
  EXPECT_EQ(m.whole_run.status, MetricsStatus::kOk);
  EXPECT_EQ(m.after_transient.status, MetricsStatus::kEmptyWindow);
  EXPECT_STREQ(MetricsStatusName(m.after_transient.status), "empty_window");
  EXPECT_EQ(m.after_transient.message, "no sample at or after t = 20 s (the run ends at t = 10 s)");
  EXPECT_EQ(m.after_transient.num_samples, 0u);
  ASSERT_EQ(m.after_transient.channels.size(), 2u);
  EXPECT_TRUE(std::isnan(m.after_transient.channels[0].rmse));
  EXPECT_TRUE(std::isnan(m.after_transient.channels[1].iae));

  const WindowMetrics none = ComputeWindowMetrics(Eigen::VectorXd(0), Eigen::MatrixXd(0, 1),
                                                  Eigen::MatrixXd(0, 0), kNoBounds, kNoBounds, 0);
  EXPECT_EQ(none.status, MetricsStatus::kEmptyWindow);
  EXPECT_EQ(none.message, "no sample at or after t = 0 s (the run has no samples)");
}

TEST(MetricsTest, NonFiniteSignalInTheWindowIsAStatus) {
  const Eigen::VectorXd t = Times();
  Eigen::MatrixXd e = Eigen::MatrixXd::Ones(kSamples, 2);
  e(8, 1) = kNan;  // t = 1 s, before the transient
  TrackingMetrics m = ComputeTrackingMetrics(t, e, kNoInputs, kNoBounds, kNoBounds, 5.0);
  EXPECT_EQ(m.whole_run.status, MetricsStatus::kNonFiniteSignal);
  EXPECT_EQ(m.whole_run.message, "error column 1 is nan at t = 1 s");
  EXPECT_TRUE(std::isnan(m.whole_run.channels[0].rmse));
  EXPECT_EQ(m.after_transient.status, MetricsStatus::kOk);

  Eigen::MatrixXd u = Eigen::MatrixXd::Zero(kSamples, 1);
  u(60, 0) = std::numeric_limits<double>::infinity();
  Eigen::VectorXd lo(1), hi(1);
  lo << -1;
  hi << 1;
  m = ComputeTrackingMetrics(t, Eigen::MatrixXd::Ones(kSamples, 1), u, lo, hi, 5.0);
  EXPECT_EQ(m.after_transient.status, MetricsStatus::kNonFiniteSignal);
  EXPECT_EQ(m.after_transient.message, "input column 0 is inf at t = 7.5 s");
}

TEST(MetricsDeathTest, CallerBugsAbort) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const Eigen::VectorXd t = Times();
  EXPECT_DEATH(ComputeWindowMetrics(t, Eigen::MatrixXd::Ones(80, 1), kNoInputs, kNoBounds,
                                    kNoBounds, 0),
               "e has 80 rows for 81 times");
  Eigen::VectorXd bad = t;
  bad[10] = bad[9];
  EXPECT_DEATH(ComputeWindowMetrics(bad, Eigen::MatrixXd::Ones(kSamples, 1), kNoInputs,
                                    kNoBounds, kNoBounds, 0),
               "not strictly increasing at index 10");
  EXPECT_DEATH(Percentile({}, 50), "empty set");
  EXPECT_DEATH(Percentile({1.0, kNan}, 50), "NaN");
  EXPECT_DEATH(Percentile({1.0}, 101), "outside");
}

TEST(MetricsTest, PercentileInterpolatesLinearlyBetweenOrderStatistics) {
  const std::vector<double> v = {4, 1, 3, 2};  // unsorted on purpose
  EXPECT_EQ(Percentile(v, 0), 1.0);
  EXPECT_EQ(Percentile(v, 100), 4.0);
  EXPECT_DOUBLE_EQ(Percentile(v, 50), 2.5);   // h = 1.5
  EXPECT_DOUBLE_EQ(Percentile(v, 25), 1.75);  // h = 0.75
  EXPECT_DOUBLE_EQ(Percentile(v, 95), 3.85);  // h = 2.85 (numpy.percentile agrees)
  EXPECT_EQ(Percentile({7.0}, 37), 7.0);
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(Percentile({1.0, inf}, 0), 1.0);
  EXPECT_EQ(Percentile({1.0, inf}, 50), inf);
  EXPECT_EQ(Percentile({inf, inf}, 50), inf);
}

TEST(MetricsTest, DistributionAndStepTimeSummaries) {
  const DistributionSummary s = SummarizeDistribution({3, 1, 2, 5, 4});
  EXPECT_EQ(s.count, 5u);
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
  EXPECT_DOUBLE_EQ(s.stddev, std::sqrt(2.5));  // (4 + 1 + 0 + 1 + 4) / 4
  EXPECT_EQ(s.min, 1.0);
  EXPECT_EQ(s.median, 3.0);
  EXPECT_DOUBLE_EQ(s.p95, 4.8);  // h = 3.8
  EXPECT_EQ(s.max, 5.0);
  EXPECT_EQ(s.worst, 5.0);
  EXPECT_EQ(SummarizeDistribution({3, 1, 2, 5, 4}, /*higher_is_worse=*/false).worst, 1.0);
  EXPECT_EQ(SummarizeDistribution({2.5}).stddev, 0.0);
  const DistributionSummary empty = SummarizeDistribution({});
  EXPECT_EQ(empty.count, 0u);
  EXPECT_TRUE(std::isnan(empty.mean));
  EXPECT_TRUE(std::isnan(empty.p95));

  std::vector<double> times;
  for (int i = 1; i <= 100; ++i) times.push_back(i * 1e-6);
  const StepTimeSummary st = SummarizeStepTimes(times);
  EXPECT_EQ(st.count, 100u);
  EXPECT_NEAR(st.median, 50.5e-6, 1e-18);
  EXPECT_NEAR(st.p99, 99.01e-6, 1e-18);  // h = 98.01
  EXPECT_DOUBLE_EQ(st.max, 100e-6);
  EXPECT_NEAR(st.mean, 50.5e-6, 1e-18);
  EXPECT_EQ(SummarizeStepTimes({}).count, 0u);
}

}  // namespace
}  // namespace metrics_test
}  // namespace trms
