#include "trms/excitation.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "trms/errors.h"

namespace trms {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

ExcitationType ParseExcitationType(const std::string& name) {
  if (name == "multisine") return ExcitationType::kMultisine;
  if (name == "prbs") return ExcitationType::kPrbs;
  if (name == "chirp") return ExcitationType::kChirp;
  if (name == "step") return ExcitationType::kStep;
  throw InputError("`excitation`: unknown type '" + name +
                   "' (expected multisine, prbs, chirp or step)");
}

bool ExcitationOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(std::isfinite(dt) && dt > 0)) return fail("dt must be > 0");
  if (!(std::isfinite(duration) && duration >= 2 * dt)) return fail("duration must be >= 2 dt");
  if (duration / dt > 1e7) return fail("duration / dt exceeds the limit of 1e7 samples");
  if (!(amplitude_m >= 0 && amplitude_t >= 0 && std::isfinite(amplitude_m) &&
        std::isfinite(amplitude_t)))
    return fail("amplitudes must be finite and >= 0");
  if (!(f_min > 0 && f_max > f_min && std::isfinite(f_max))) return fail("need 0 < f_min < f_max");
  if (num_frequencies < 1) return fail("num_frequencies must be >= 1");
  if (!(prbs_hold >= dt && step_hold >= dt)) return fail("hold times must be >= dt");
  return true;
}

ExcitationOptions DefaultExcitation(const Parameters& p) {
  ExcitationOptions o;
  if (p.structure.input != InputKind::kVoltage) return o;
  const double gain[kNu] = {p.kum, p.kut};
  o.amplitude_m /= gain[0];
  o.amplitude_t /= gain[1];
  for (int j = 0; j < kNu; ++j) {
    o.u_min[j] /= gain[j];
    o.u_max[j] /= gain[j];
  }
  return o;
}

InputSequence MakeExcitation(const InputVector& u_hover, const ExcitationOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError("excitation: " + why);
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const size_t n = static_cast<size_t>(std::llround(o.duration / o.dt)) + 1;
  const double amp[kNu] = {o.amplitude_m, o.amplitude_t};
  InputSequence seq;
  seq.t.resize(n);
  seq.u.resize(n);
  for (size_t k = 0; k < n; ++k) seq.t[k] = static_cast<double>(k) * o.dt;

  // Per-channel pattern generators (independent for the two inputs, so the
  // experiment excites both and their coupling).
  for (int j = 0; j < kNu; ++j) {
    std::vector<double> e(n, 0.0);
    switch (o.type) {
      case ExcitationType::kMultisine: {
        // Log-spaced lines with random phases (Schroeder-like crest factor is
        // not needed at these amplitudes); normalised to peak amplitude.
        const int m = o.num_frequencies;
        std::vector<double> f(m), ph(m);
        // Channel j's grid is offset by half a line so the two inputs share
        // no frequency: f_i = f_min (f_max / f_min)^((i + j/2) / (m - 1/2)).
        for (int i = 0; i < m; ++i) {
          const double r = (i + 0.5 * j) / (m - 0.5);
          f[i] = o.f_min * std::pow(o.f_max / o.f_min, r);
          ph[i] = 2 * kPi * uni(rng);
        }
        double peak = 0;
        for (size_t k = 0; k < n; ++k) {
          double v = 0;
          for (int i = 0; i < m; ++i) v += std::sin(2 * kPi * f[i] * seq.t[k] + ph[i]);
          e[k] = v;
          peak = std::max(peak, std::abs(v));
        }
        for (double& v : e) v = peak > 0 ? v / peak : 0;
        break;
      }
      case ExcitationType::kPrbs: {
        // Random binary levels held for a random multiple of prbs_hold.
        double level = uni(rng) < 0.5 ? -1.0 : 1.0;
        double next = 0;
        for (size_t k = 0; k < n; ++k) {
          if (seq.t[k] >= next) {
            level = uni(rng) < 0.5 ? -1.0 : 1.0;
            next = seq.t[k] + o.prbs_hold * (1 + std::floor(3 * uni(rng)));
          }
          e[k] = level;
        }
        break;
      }
      case ExcitationType::kChirp: {
        // Exponential sweep f_min -> f_max over the duration.
        const double T = o.duration;
        const double kk = std::log(o.f_max / o.f_min);
        const double ph0 = 2 * kPi * uni(rng);
        for (size_t k = 0; k < n; ++k) {
          const double t = seq.t[k];
          const double phase = 2 * kPi * o.f_min * T / kk * (std::exp(kk * t / T) - 1);
          e[k] = std::sin(phase + ph0 + (j == 1 ? kPi / 2 : 0));
        }
        break;
      }
      case ExcitationType::kStep: {
        // Staircase of random levels in [-1, 1], one every step_hold seconds,
        // the two channels shifted by half a hold.
        double level = 0;
        double next = j == 0 ? o.step_hold : 1.5 * o.step_hold;
        for (size_t k = 0; k < n; ++k) {
          if (seq.t[k] >= next) {
            level = 2 * uni(rng) - 1;
            next += o.step_hold;
          }
          e[k] = level;
        }
        break;
      }
    }
    for (size_t k = 0; k < n; ++k) {
      seq.u[k](j) = std::clamp(u_hover(j) + amp[j] * e[k], o.u_min[j], o.u_max[j]);
    }
  }
  return seq;
}

double NoiseScale(int i) {
  static constexpr double kScale[kNx] = {1, 1, 10, 10, 100, 100};
  return kScale[i];
}

}  // namespace trms
