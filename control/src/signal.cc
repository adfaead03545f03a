#include "trms/signal.h"

#include <algorithm>
#include <cmath>

namespace trms {

namespace {
constexpr double kTwoPi = 6.28318530717958647692;
constexpr double kSettled = 40;      // jumps older than kSettled tau have settled
constexpr long kMaxSquareJumps = 10000;

// Adds the prefilter's deviation from the raw jump of J at T to out (value,
// rate, second derivative): the filtered value is the raw one minus
// J (1 + sigma) e^-sigma (signal.h).
void AddFilteredJump(double t, double T, double J, double tau, double out[3]) {
  if (!(T > 0) || t < T) return;
  const double sigma = (t - T) / tau;
  if (sigma > kSettled) return;
  const double e = std::exp(-sigma);
  out[0] -= J * (1 + sigma) * e;
  out[1] += J * sigma * e / tau;
  out[2] += J * (1 - sigma) * e / (tau * tau);
}
}  // namespace

const char* SignalTermTypeName(SignalTermType t) {
  switch (t) {
    case SignalTermType::kConstant: return "constant";
    case SignalTermType::kStep: return "step";
    case SignalTermType::kSine: return "sine";
    case SignalTermType::kSquare: return "square";
    case SignalTermType::kPulse: return "pulse";
    case SignalTermType::kCsv: return "csv";
  }
  return "unknown";
}

double SignalTerm::operator()(double t) const {
  switch (type) {
    case SignalTermType::kConstant:
      return value;
    case SignalTermType::kStep:
      return t >= time ? amplitude : 0.0;
    case SignalTermType::kSine:
      return offset + amplitude * std::sin(kTwoPi * t / period + phase);
    case SignalTermType::kSquare: {
      // The fraction of the period, so the switching instants are exact
      // (no sign test on a rounded sine near its zeros).
      const double cycles = t / period + phase / kTwoPi;
      const double frac = cycles - std::floor(cycles);
      return offset + (frac < 0.5 ? amplitude : -amplitude);
    }
    case SignalTermType::kPulse:
      return (t >= start && t < start + width) ? amplitude : 0.0;
    case SignalTermType::kCsv: {
      if (t <= table_t.front()) return table_v.front();
      if (t >= table_t.back()) return table_v.back();
      // First row with time > t; t lies in [table_t[i-1], table_t[i]).
      const size_t i = static_cast<size_t>(
          std::upper_bound(table_t.begin(), table_t.end(), t) - table_t.begin());
      if (!linear) return table_v[i - 1];
      const double a = (t - table_t[i - 1]) / (table_t[i] - table_t[i - 1]);
      return table_v[i - 1] + a * (table_v[i] - table_v[i - 1]);
    }
  }
  return 0.0;
}

void SignalTerm::Eval(double t, double tau, double out[3]) const {
  out[0] = (*this)(t);
  out[1] = out[2] = 0;
  const bool filter = tau > 0;
  switch (type) {
    case SignalTermType::kConstant:
      return;
    case SignalTermType::kSine: {
      const double w = kTwoPi / period;
      const double arg = w * t + phase;
      out[1] = amplitude * w * std::cos(arg);
      out[2] = -amplitude * w * w * std::sin(arg);
      return;
    }
    case SignalTermType::kStep:
      if (filter) AddFilteredJump(t, time, amplitude, tau, out);
      return;
    case SignalTermType::kPulse:
      if (filter) {
        AddFilteredJump(t, start, amplitude, tau, out);
        AddFilteredJump(t, start + width, -amplitude, tau, out);
      }
      return;
    case SignalTermType::kSquare: {
      if (!filter) return;
      // Switch k at cycles = k/2 (t_k = (k/2 - phase/2pi) period): to
      // +amplitude for even k, to -amplitude for odd k.
      const double c0 = phase / kTwoPi;
      const double lo = std::max(0.0, t - kSettled * tau);
      double k_hi = std::floor(2 * (t / period + c0));
      double k_lo = std::ceil(2 * (lo / period + c0));
      if (!(k_hi - k_lo < kMaxSquareJumps)) k_lo = k_hi - (kMaxSquareJumps - 1);
      for (double k = k_lo; k <= k_hi; k += 1) {
        const double T = (k / 2 - c0) * period;
        const bool even = std::fmod(k, 2.0) == 0;
        AddFilteredJump(t, T, even ? 2 * amplitude : -2 * amplitude, tau, out);
      }
      return;
    }
    case SignalTermType::kCsv: {
      if (linear) {
        if (t < table_t.front() || t >= table_t.back()) return;
        const size_t i = static_cast<size_t>(
            std::upper_bound(table_t.begin(), table_t.end(), t) - table_t.begin());
        out[1] = (table_v[i] - table_v[i - 1]) / (table_t[i] - table_t[i - 1]);
        return;
      }
      if (!filter) return;
      const double lo = t - kSettled * tau;
      size_t i = static_cast<size_t>(
          std::lower_bound(table_t.begin(), table_t.end(), lo) - table_t.begin());
      for (i = std::max<size_t>(i, 1); i < table_t.size() && table_t[i] <= t; ++i) {
        AddFilteredJump(t, table_t[i], table_v[i] - table_v[i - 1], tau, out);
      }
      return;
    }
  }
}

void Signal::Eval(double t, double tau, double out[3]) const {
  out[0] = out[1] = out[2] = 0;
  for (const auto& term : terms_) {
    double o[3];
    term.Eval(t, tau, o);
    for (int i = 0; i < 3; ++i) out[i] += o[i];
  }
}

double Signal::operator()(double t) const {
  double sum = 0;
  for (const auto& term : terms_) sum += term(t);
  return sum;
}

}  // namespace trms
