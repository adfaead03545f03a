#include "trms/validation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>


#include "trms/excitation.h"
#include "trms/fit.h"
#include "trms/shooting.h"

namespace trms {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// |y_sim - y| beyond this many measured ranges of an angle: diverged.
constexpr double kDivergedRanges = 2.0;

std::string Fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::vector<ChannelScore> Scores(const Log& log, const std::vector<StateVector>& x,
                                 const std::array<bool, kNx>& channels) {
  std::vector<ChannelScore> out;
  for (int c = 0; c < kNx; ++c) {
    if (!channels[c] || !log.measured[c]) continue;
    std::vector<double> y(log.size()), ys(log.size());
    for (size_t k = 0; k < log.size(); ++k) {
      y[k] = log.x[k](c);
      ys[k] = x[k](c);
    }
    out.push_back({c, FitPercent(y, ys), Rmse(y, ys)});
  }
  return out;
}
}  // namespace

double FitPercent(const std::vector<double>& y, const std::vector<double>& y_sim) {
  if (y.empty() || y.size() != y_sim.size()) return kNaN;
  double mean = 0;
  for (double v : y) mean += v;
  mean /= static_cast<double>(y.size());
  double err = 0, dev = 0;
  for (size_t k = 0; k < y.size(); ++k) {
    err += (y[k] - y_sim[k]) * (y[k] - y_sim[k]);
    dev += (y[k] - mean) * (y[k] - mean);
  }
  if (!(dev > 0)) return kNaN;
  return 100.0 * (1.0 - std::sqrt(err) / std::sqrt(dev));
}

double NoiseLimitedFitPercent(const std::vector<double>& y, double sigma) {
  if (y.size() < 2 || !(sigma > 0)) return kNaN;
  double mean = 0;
  for (double v : y) mean += v;
  mean /= static_cast<double>(y.size());
  double dev = 0;
  for (double v : y) dev += (v - mean) * (v - mean);
  if (!(dev > 0)) return kNaN;
  return 100.0 * (1.0 - sigma / std::sqrt(dev / static_cast<double>(y.size())));
}

double Rmse(const std::vector<double>& y, const std::vector<double>& y_sim) {
  if (y.empty() || y.size() != y_sim.size()) return kNaN;
  double err = 0;
  for (size_t k = 0; k < y.size(); ++k) err += (y[k] - y_sim[k]) * (y[k] - y_sim[k]);
  return std::sqrt(err / static_cast<double>(y.size()));
}

Divergence DetectDivergence(const Log& log, const SimulationResult& sim,
                            const std::array<bool, kNx>& channels) {
  Divergence d;
  std::array<double, kNx> range{};
  for (int c : {kAlphaV, kAlphaH}) {
    if (!channels[c] || !log.measured[c]) continue;
    double lo = log.x[0](c), hi = lo;
    for (const StateVector& x : log.x) {
      lo = std::min(lo, x(c));
      hi = std::max(hi, x(c));
    }
    range[c] = hi - lo;
  }
  const size_t n = std::min(sim.x.size(), log.size());
  for (size_t k = 0; k < n; ++k) {
    for (int c : {kAlphaV, kAlphaH}) {
      if (!(range[c] > 0)) continue;
      const double err = std::abs(sim.x[k](c) - log.x[k](c));
      if (!(err <= kDivergedRanges * range[c])) {
        d.diverged = true;
        d.at_s = log.t[k];
        d.reason = std::string(StateName(c)) + " departs from the measurement by " + Fmt(err) +
                   " rad, more than twice its measured range " + Fmt(range[c]) + " rad";
        return d;
      }
    }
  }
  if (!sim.outcome.ok()) {
    d.diverged = true;
    d.at_s = sim.outcome.t;
    d.reason = sim.outcome.message.empty() ? SimStatusName(sim.outcome.status) : sim.outcome.message;
  }
  return d;
}

LogValidation ValidateOnLog(const std::string& name, const Log& log, const Parameters& params,
                            const StateVector& x0, const std::array<bool, kNx>& channels,
                            const SimulatorOptions& options) {
  LogValidation v;
  v.name = name;
  v.x0 = x0;
  v.simulation = Simulate(params, x0, log.t, log.u, log.d, DisturbanceFn(), options);
  v.divergence = DetectDivergence(log, v.simulation, channels);
  if (!v.ok()) return v;
  v.scores = Scores(log, v.simulation.x, channels);
  return v;
}

bool PredictionOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(std::isfinite(horizon_seconds) && horizon_seconds > 0))
    return fail("`prediction_horizon` must be > 0 s");
  if (substeps < 1 || substeps > 1000) return fail("substeps must be in [1, 1000]");
  for (int c = 0; c < kNx; ++c) {
    if (!(std::isfinite(noise_sigma[c]) && noise_sigma[c] >= 0))
      return fail(std::string("noise level of ") + StateName(c) + " must be >= 0");
  }
  return simulator.IsValid(why);
}

namespace {

// Least-squares fit of the state at t[k_begin] on the samples
// k_begin .. k_end - 1 (parameters fixed), from `guess`. False when the model
// cannot be evaluated from the guess or Ceres fails.
bool FitPastState(const SegmentData& base, size_t k_begin, size_t k_end, StateVector* s) {
  SegmentData d = base;
  d.k_begin = k_begin;
  d.k_end = k_end;
  d.measure_last = false;
  d.continuity = false;
  const SegmentStateFit fit = FitSegmentState(d, *s, 50);
  if (!fit.improved) return false;
  *s = fit.x;
  return true;
}

}  // namespace

KStepPrediction PredictKStep(const Log& log, const Parameters& params, const StateVector& x0,
                             const std::array<bool, kNx>& channels,
                             const PredictionOptions& o) {
  KStepPrediction out;
  out.horizon_seconds = o.horizon_seconds;
  const size_t n = log.size();
  if (n < 2) {
    out.message = "fewer than 2 samples";
    return out;
  }
  std::vector<double> dt(n - 1);
  for (size_t k = 0; k + 1 < n; ++k) dt[k] = log.t[k + 1] - log.t[k];
  std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
  const size_t per =
      std::max<size_t>(1, static_cast<size_t>(std::llround(o.horizon_seconds / dt[dt.size() / 2])));
  for (size_t k = 0; k + 1 < n; k += per) out.window_starts.push_back(k);

  // The state fits' residuals: every used channel the log measures.
  SegmentData base;
  base.log = &log;
  base.substeps = o.substeps;
  base.block_size = kCompactBlock;
  base.slot.fill(-1);
  base.constant = params;
  base.scale.fill(1.0);
  for (int c = 0; c < kNx; ++c) {
    if (!channels[c] || !log.measured[c]) continue;
    double estimated = 0;
    if (!(o.noise_sigma[c] > 0)) {
      std::vector<double> y(n);
      for (size_t k = 0; k < n; ++k) y[k] = log.x[k](c);
      estimated = EstimateNoiseSigma(y);
    }
    const double sigma = std::max(CombinedNoiseLevel(o.noise_sigma[c], estimated, o.quantization[c]),
                                  1e-9 * NoiseScale(c));
    base.channels[base.num_channels++] = c;
    base.inv_sigma[c] = 1.0 / sigma;
  }
  if (base.num_channels == 0) {
    out.message = "none of the channels is in the log";
    return out;
  }
  std::vector<StateVector> guess;  // GuessStates, computed on the first failed fit

  out.x.assign(n, StateVector::Zero());
  for (size_t w = 0; w < out.window_starts.size(); ++w) {
    const size_t kw = out.window_starts[w];
    const size_t kend = w + 1 < out.window_starts.size() ? out.window_starts[w + 1] : n - 1;
    // The state at kb from the past window [kb, kw), then simulated from kb.
    size_t kb = kw;
    StateVector s = x0;
    if (w > 0) {
      kb = out.window_starts[w - 1];
      s = out.x[kb];  // the previous window's restart state
      if (!FitPastState(base, kb, kw, &s)) {
        if (guess.empty()) guess = GuessStates(log, params);
        s = guess[kb];
        if (!FitPastState(base, kb, kw, &s)) {
          out.message = "the state fit on [" + Fmt(log.t[kb]) + ", " + Fmt(log.t[kw]) +
                        ") s failed";
          out.x.clear();
          return out;
        }
      }
    }
    const size_t last = w + 1 < out.window_starts.size() ? kend : n - 1;
    std::vector<double> t(log.t.begin() + static_cast<long>(kb),
                          log.t.begin() + static_cast<long>(last) + 1);
    std::vector<InputVector> u(log.u.begin() + static_cast<long>(kb),
                               log.u.begin() + static_cast<long>(last) + 1);
    std::vector<DisturbanceVector> d;
    if (log.has_disturbance) {
      d.assign(log.d.begin() + static_cast<long>(kb), log.d.begin() + static_cast<long>(last) + 1);
    }
    const SimulationResult sim = Simulate(params, s, t, u, d, DisturbanceFn(), o.simulator);
    if (!sim.outcome.ok()) {
      out.message = "the prediction of the window at t = " + Fmt(log.t[kw]) + " s failed at t = " +
                    Fmt(sim.outcome.t) + " s: " + sim.outcome.message;
      out.x.clear();
      return out;
    }
    // Predicted samples kw .. kend - 1 (the last window also kend = n - 1).
    const size_t stop = w + 1 < out.window_starts.size() ? kend : n;
    for (size_t k = kw; k < stop; ++k) out.x[k] = sim.x[k - kb];
  }
  out.scores = Scores(log, out.x, channels);
  for (ChannelScore& s : out.scores) {
    std::vector<double> y(n);
    for (size_t k = 0; k < n; ++k) y[k] = log.x[k](s.channel);
    s.noise_limited_fit_percent = NoiseLimitedFitPercent(y, 1.0 / base.inv_sigma[s.channel]);
  }
  out.ok = true;
  return out;
}

}  // namespace trms
