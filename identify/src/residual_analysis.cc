#include "trms/residual_analysis.h"

#include <algorithm>
#include <cmath>

namespace trms {

bool ResidualTestOptions::IsValid(std::string* why) const {
  if (max_lag < 1 || max_lag > 10000) {
    if (why) *why = "`residual_lags` must be in [1, 10000]";
    return false;
  }
  return true;
}

double NormalQuantile(double p) {
  // Bisection on the CDF 0.5 erfc(-z / sqrt 2): monotone, 200 halvings of
  // [-40, 40] reach double precision.
  double lo = -40, hi = 40;
  for (int i = 0; i < 200 && hi - lo > 1e-15 * (1 + std::abs(lo)); ++i) {
    const double mid = 0.5 * (lo + hi);
    if (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p) lo = mid;
    else hi = mid;
  }
  return 0.5 * (lo + hi);
}

namespace {

std::vector<double> Centered(std::vector<double> v, double* ss) {
  double mean = 0;
  for (double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  *ss = 0;
  for (double& x : v) {
    x -= mean;
    *ss += x * x;
  }
  return v;
}

// sum_k a_k b_{k - tau} over the overlap (b shifted by tau).
double Lagged(const std::vector<double>& a, const std::vector<double>& b, int tau) {
  const long n = static_cast<long>(a.size());
  double s = 0;
  for (long k = std::max(0L, static_cast<long>(tau)); k < n && k - tau < n; ++k) {
    if (k - tau < 0) continue;
    s += a[k] * b[k - tau];
  }
  return s;
}

void Verdict(Correlation* c, int first_tested, double band, double band_sim) {
  c->max_abs = 0;
  c->max_lag = 0;
  c->lags_outside = 0;
  for (size_t i = 0; i < c->lags.size(); ++i) {
    if (c->lags[i] < first_tested) continue;
    const double a = std::abs(c->values[i]);
    if (a > c->max_abs) {
      c->max_abs = a;
      c->max_lag = c->lags[i];
    }
    if (a > band) ++c->lags_outside;
  }
  c->pass = c->max_abs <= band_sim;
}

}  // namespace

ChannelResidualTest TestResiduals(int channel, const std::vector<double>& e_raw,
                                  const std::vector<InputVector>& u,
                                  const ResidualTestOptions& o) {
  ChannelResidualTest t;
  t.channel = channel;
  t.samples = e_raw.size();
  const int M = std::min<int>(o.max_lag, static_cast<int>(e_raw.size()) - 1);
  if (M < 1 || u.size() != e_raw.size()) return t;
  const double n = static_cast<double>(e_raw.size());
  t.band = NormalQuantile(0.995) / std::sqrt(n);
  double see = 0;
  const std::vector<double> e = Centered(e_raw, &see);
  std::array<std::vector<double>, kNu> uc;
  std::array<double, kNu> suu{};
  int tested = see > 0 ? M : 0;
  for (int j = 0; j < kNu; ++j) {
    std::vector<double> v(u.size());
    for (size_t k = 0; k < u.size(); ++k) v[k] = u[k](j);
    uc[j] = Centered(v, &suu[j]);
    // An input constant to rounding carries no correlation.
    if (see > 0 && suu[j] > 1e-24 * n) tested += M;
  }
  t.band_simultaneous =
      tested > 0 ? NormalQuantile(1 - 0.005 / tested) / std::sqrt(n) : t.band;
  if (!(see > 0)) return t;  // zero residuals: nothing to test
  Correlation& a = t.autocorrelation;
  a.defined = true;
  for (int tau = 0; tau <= M; ++tau) {
    a.lags.push_back(tau);
    a.values.push_back(Lagged(e, e, -tau) / see);
  }
  Verdict(&a, 1, t.band, t.band_simultaneous);
  t.pass = a.pass;
  for (int j = 0; j < kNu; ++j) {
    Correlation& c = t.cross[j];
    for (int tau = -M; tau <= M; ++tau) c.lags.push_back(tau);
    if (!(suu[j] > 1e-24 * n)) {
      c.values.assign(c.lags.size(), 0.0);
      continue;  // undefined: passes, reported as not defined
    }
    c.defined = true;
    const double norm = std::sqrt(see * suu[j]);
    for (int tau = -M; tau <= M; ++tau) c.values.push_back(Lagged(e, uc[j], tau) / norm);
    // From tau = 1 (the header's "Tested lags"): lag 0 is reported only.
    Verdict(&c, 1, t.band, t.band_simultaneous);
    t.pass = t.pass && c.pass;
  }
  return t;
}

}  // namespace trms
