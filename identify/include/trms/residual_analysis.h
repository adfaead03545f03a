// Residual analysis as MATLAB's `resid`: per channel, the autocorrelation of
// the residuals e = y - y_hat and their cross-correlation with each input.
//
//   r_ee(tau) = sum_k e~_k e~_{k+tau} / sum_k e~_k^2,             tau = 0 .. M
//   r_eu(tau) = sum_k e~_k u~_{k-tau} / sqrt(sum e~^2 sum u~^2),  tau = -M .. M
//
// (e~, u~: mean removed; sums over the overlapping samples, normalised by the
// full sums: the biased estimate, |r| <= 1.) For white residuals independent
// of the input each r(tau), tau != 0 for r_ee, is approximately N(0, 1/N): the
// 99 % band is +-2.58 / sqrt(N) per lag (`band`, drawn in the plots).
//
// Verdict. Testing many lags against a per-lag band flags a white residual
// by chance (with 25 lags at 99 % one in five times), so a channel PASSES when
// the largest |r| over the tested lags stays within the simultaneous 99 %
// band (`band_simultaneous` = z / sqrt(N), z the normal quantile of
// 1 - 0.005 / L, L the number of lags tested for that channel: Bonferroni).
// Tested lags: r_ee at tau = 1 .. M, and r_eu at tau = 1 .. M for each excited
// input (the residual's dependence on past inputs). tau <= 0 (the input
// depending on the present and past residuals) is reported but not tested: in
// a closed-loop experiment the controller feeds the noise back into the
// input, so that correlation is there even for the true model -- at tau = 0
// too, when the controller acts on the sample it logs beside its output
// (measured: |r_eu(0)| 0.23 at the optimum of a fit to closed-loop logs of
// trms's own model, the band 0.06). The model has no feedthrough (log row k's input acts from t_k on, so
// y_k does not depend on it), so lag 0 holds nothing lags 1 .. M miss. A channel that fails
// is one the fit misses: the residual still holds structure (autocorrelation)
// or input dependence (cross-correlation) beyond the noise, left by the model's
// structure or by a local minimum of the fit (a fit from another start that
// ends at a lower cost tells them apart; measured: both angles of angles-only
// closed-loop logs flagged at a local minimum, white at the optimum).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "trms/model.h"

namespace trms {

struct Correlation {
  std::vector<int> lags;
  std::vector<double> values;  // normalised correlation per lag
  bool defined = false;        // false for a constant series (no correlation)
  double max_abs = 0;          // over the tested lags
  int max_lag = 0;             // where max_abs is
  int lags_outside = 0;        // tested lags with |r| > band
  bool pass = true;            // max_abs <= band_simultaneous (or undefined)
};

struct ChannelResidualTest {
  int channel = 0;                           // state index
  size_t samples = 0;                        // N
  double band = 0;                           // 2.58 / sqrt(N)
  double band_simultaneous = 0;              // the verdict's band (see above)
  Correlation autocorrelation;               // tau = 0 .. M
  std::array<Correlation, kNu> cross{};      // with tau_m, tau_t; tau = -M .. M
  bool pass = true;                          // every test of the channel passes
};

struct ResidualTestOptions {
  int max_lag = 25;  // M
  bool IsValid(std::string* why) const;
};

// Tests of one channel's residuals `e` against the inputs `u` (same length).
ChannelResidualTest TestResiduals(int channel, const std::vector<double>& e,
                                  const std::vector<InputVector>& u,
                                  const ResidualTestOptions& options = ResidualTestOptions());

// The normal quantile (inverse CDF) of p in (0, 1).
double NormalQuantile(double p);

}  // namespace trms
