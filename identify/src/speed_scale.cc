#include "trms/speed_scale.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <limits>

#include <ceres/jet.h>

#include "trms/errors.h"

#include "channel_subset.h"
#include "speed_scale_block.h"

namespace trms {

bool SpeedScaleChannelAllowed(int channel) { return channel == kOmegaM || channel == kOmegaT; }

std::array<bool, kNx> ParseSpeedScaleChannels(const std::string& list) {
  return ParseChannelSubset(list, {"fit_speed_scale", SpeedScaleChannelAllowed, "a rotor speed",
                                   "(a speed scale is fitted on omega_m and omega_t only)"});
}

Log ScaleSpeedColumns(const Log& log, const std::array<double, kNx>& scale) {
  Log out = log;
  for (StateVector& x : out.x) {
    for (int c = 0; c < kNx; ++c) {
      if (scale[c] > 0) x(c) *= scale[c];
    }
  }
  return out;
}

SpeedScaleSegmentCost::SpeedScaleSegmentCost(std::unique_ptr<ceres::CostFunction> inner,
                                             const SegmentData& data,
                                             const std::vector<int>& scale_channels)
    : inner_(std::move(inner)), data_(data) {
  TRMS_DEMAND(inner_ != nullptr && !scale_channels.empty());
  num_inner_blocks_ = static_cast<int>(inner_->parameter_block_sizes().size());
  scale_index_ = SubsetSlotIndex(data, scale_channels);
  scale_channels_ = scale_channels;
  set_num_residuals(inner_->num_residuals());
  *mutable_parameter_block_sizes() = inner_->parameter_block_sizes();
  mutable_parameter_block_sizes()->push_back(static_cast<int>(scale_channels.size()));
}

bool SpeedScaleSegmentCost::Evaluate(double const* const* parameters, double* residuals,
                                     double** jacobians) const {
  const double* theta = parameters[num_inner_blocks_];
  const std::vector<int32_t>& sizes = parameter_block_sizes();
  const int ns = sizes.back();
  std::array<double, kNx> q{};  // x = q x~ per state component
  q.fill(1.0);
  for (size_t i = 0; i < scale_channels_.size(); ++i) q[scale_channels_[i]] = std::exp(theta[i]);
  // The segment states in rad/s: blocks 0 (s_j) and, with continuity, 2 (s_{j+1}).
  const int state_blocks[2] = {0, data_.continuity ? 2 : -1};
  std::array<std::array<double, kNx>, 2> s{};
  std::vector<const double*> inner_params(parameters, parameters + num_inner_blocks_);
  for (int b = 0; b < 2; ++b) {
    if (state_blocks[b] < 0) continue;
    for (int i = 0; i < kNx; ++i) s[b][i] = q[i] * parameters[state_blocks[b]][i];
    inner_params[state_blocks[b]] = s[b].data();
  }
  double* J_scale = jacobians ? jacobians[num_inner_blocks_] : nullptr;
  // The state Jacobians are needed for theta's even when Ceres does not ask for them.
  std::array<std::vector<double>, 2> own;
  std::vector<double*> inner_jac;
  if (jacobians) {
    inner_jac.assign(jacobians, jacobians + num_inner_blocks_);
    for (int b = 0; b < 2; ++b) {
      const int blk = state_blocks[b];
      if (blk < 0 || inner_jac[blk] || !J_scale) continue;
      own[b].assign(static_cast<size_t>(num_residuals()) * kNx, 0.0);
      inner_jac[blk] = own[b].data();
    }
  }
  if (!inner_->Evaluate(inner_params.data(), residuals, jacobians ? inner_jac.data() : nullptr))
    return false;
  if (J_scale) std::fill(J_scale, J_scale + static_cast<size_t>(num_residuals()) * ns, 0.0);
  const Log& log = *data_.log;
  const int samples = data_.NumMeasurementSamples();
  const int measurement_rows = samples * data_.num_channels;
  for (int row = 0; row < num_residuals(); ++row) {
    double inner_factor = 1.0;  // d r / d r_inner
    double d_theta_own = 0.0;   // d r / d theta_q through the measurement itself
    int own_q = -1;
    double g = 1.0;             // the loss' d r~ / d r (continuity rows: none)
    if (row < measurement_rows) {
      const int k = row / data_.num_channels, c = row % data_.num_channels;
      const StateVector& y = log.x[data_.k_begin + static_cast<size_t>(k)];
      double r = residuals[row];
      own_q = scale_index_[c];
      if (own_q >= 0) {
        // r_inner = (x - y') / sigma'; r = (x / Q - y') / sigma', Q = exp(theta).
        const int ch = data_.channels[c];
        const double inv_sigma = data_.inv_sigma[ch];
        const double inv_q = 1.0 / q[ch];
        const double x = r / inv_sigma + y(ch);
        r = (x * inv_q - y(ch)) * inv_sigma;
        inner_factor = inv_q;
        d_theta_own = -x * inv_q * inv_sigma;
      }
      // The loss and its derivative d r~ / d r in one pass.
      const ceres::Jet<double, 1> rl =
          RobustResidual(ceres::Jet<double, 1>(r, 0), data_.loss, data_.loss_scale);
      residuals[row] = rl.a;
      g = rl.v[0];
    }
    if (!jacobians) continue;
    const double f = g * inner_factor;
    if (J_scale) {
      double* Jq = J_scale + static_cast<size_t>(row) * ns;
      if (own_q >= 0) Jq[own_q] += g * d_theta_own;
      // Through the states: d s_b[ch] / d theta_i = s_b[ch].
      for (int b = 0; b < 2; ++b) {
        const int blk = state_blocks[b];
        if (blk < 0) continue;
        const double* Jrow = inner_jac[blk] + static_cast<size_t>(row) * kNx;
        for (size_t i = 0; i < scale_channels_.size(); ++i) {
          const int ch = scale_channels_[i];
          Jq[i] += f * Jrow[ch] * s[b][ch];
        }
      }
    }
    for (int b = 0; b < num_inner_blocks_; ++b) {
      if (!jacobians[b]) continue;
      const bool is_state = b == state_blocks[0] || b == state_blocks[1];
      double* Jrow = jacobians[b] + static_cast<size_t>(row) * sizes[b];
      for (int i = 0; i < sizes[b]; ++i) Jrow[i] *= f * (is_state ? q[i] : 1.0);
    }
  }
  return true;
}

SpeedScaleInput PrepareSpeedScaleInput(const std::vector<FitLog>& logs, const FitOptions& options) {
  SpeedScaleInput in;
  for (int c = 0; c < kNx; ++c) {
    if (!options.fit_speed_scale[c]) continue;
    in.channels.push_back(c);
    in.start[c] = options.speed_scale_start[c] > 0 ? options.speed_scale_start[c] : 1.0;
  }
  if (!in.active()) return in;
  in.options = options;
  for (int c : in.channels) {
    in.options.noise_sigma[c] *= in.start[c];
    in.options.quantization[c] *= in.start[c];
  }
  in.logs.reserve(logs.size());  // fit_logs point into it
  for (const FitLog& l : logs) {
    TRMS_DEMAND(l.log != nullptr);
    in.logs.push_back(ScaleSpeedColumns(*l.log, in.start));
    in.fit_logs.push_back({l.name, &in.logs.back()});
  }
  return in;
}

std::string UndeterminedSpeedScaleWarning(const std::vector<std::string>& channels) {
  if (channels.empty()) return "";
  std::string list;
  for (const std::string& n : channels) list += (list.empty() ? "" : ", ") + n;
  return "`fit_speed_scale`: the rotor-speed scale of " + list +
         " is not determined by these logs (only the rotor/beam coupling terms a6, a7 pin it: "
         "excite the yaw and pitch rates more, or give the speeds in rad/s)";
}

std::vector<std::string> SpeedScaleHeader(const FitResult& fit) {
  std::vector<std::string> out;
  for (int c = 0; c < kNx; ++c) {
    if (!fit.speed_scale_fitted[c]) continue;
    char buf[160];
    if (fit.speed_scale_determined[c]) {
      std::snprintf(buf, sizeof buf, "%.6g (std error %.3g)", fit.speed_scale[c],
                    fit.speed_scale_std_error[c]);
    } else {
      std::snprintf(buf, sizeof buf, "%.6g (not determined by these logs)", fit.speed_scale[c]);
    }
    out.push_back(std::string("`fit_speed_scale`: ") + StateName(c) + " [rad/s] = " + buf +
                  " x the logged " + StateName(c) + "; the constants here are in rad/s");
  }
  return out;
}

std::string SpeedScaleCovarianceNote() {
  return "with encoder offsets or speed scales: pseudo-inverse of the reduced information "
         "(segment states, offsets and speed scales profiled out)";
}

namespace {

// The regression at one set of scales; the criterion is +inf when it fails.
struct Candidate {
  std::array<double, kNx> scale{};
  double criterion = std::numeric_limits<double>::infinity();
  InitialEstimate estimate;
  std::string error;  // why the regression failed
};

Candidate Evaluate(const std::vector<FitLog>& logs, const Parameters& base,
                   const ParameterSpec& spec, const InitialEstimateOptions& options,
                   const std::array<double, kNx>& scale) {
  Candidate out;
  out.scale = scale;
  std::vector<Log> scaled;
  scaled.reserve(logs.size());
  std::vector<FitLog> fl;
  for (const FitLog& l : logs) {
    scaled.push_back(ScaleSpeedColumns(*l.log, scale));
    fl.push_back({l.name, &scaled.back()});
  }
  try {
    out.estimate = EstimateInitialParameters(fl, base, spec, options);
  } catch (const InputError& e) {
    out.error = e.what();  // this candidate's regression failed (or left the domain)
    return out;
  }
  double c = 0;
  for (int r = 0; r < 4; ++r) {
    const double a = out.estimate.acceleration_rms[r];
    if (a > 0) c += std::pow(out.estimate.equation_rms[r] / a, 2);
  }
  if (std::isfinite(c)) out.criterion = c;
  return out;
}

}  // namespace

SpeedScaleSearch SearchSpeedScale(const std::vector<FitLog>& logs, const Parameters& base,
                                  const ParameterSpec& spec, const InitialEstimateOptions& options,
                                  const std::array<bool, kNx>& channels,
                                  double coupling_trust) {
  const auto t0 = std::chrono::steady_clock::now();
  SpeedScaleSearch out;
  std::vector<int> listed;
  for (int c = 0; c < kNx; ++c) {
    if (channels[c]) listed.push_back(c);
  }
  TRMS_DEMAND(!listed.empty());
  // Input errors are the logs', not a candidate's: reported as such.
  for (const FitLog& l : logs) {
    TRMS_DEMAND(l.log != nullptr);
    CheckLogInput(*l.log, base, "the parameter file");
  }
  Candidate best;
  std::string last_error;
  auto consider = [&](const std::array<double, kNx>& scale) {
    Candidate c = Evaluate(logs, base, spec, options, scale);
    ++out.candidates;
    if (!c.error.empty()) last_error = c.error;
    if (c.criterion < best.criterion) best = std::move(c);
  };
  // First the rotor equations' coupling (EstimateScaleFromCoupling): where it
  // pins a channel's scale to a relative standard error <= coupling_trust,
  // that is the channel's start. The criterion below hardly sees the main
  // rotor's scale (it put it 6x off on docs/identify.md's example).
  std::array<double, kNx> fixed{};
  std::vector<int> searched;
  for (int c : listed) {
    out.coupling[c] = EstimateScaleFromCoupling(logs, c);
    out.from_coupling[c] =
        out.coupling[c].ok && out.coupling[c].relative_std <= coupling_trust;
    if (out.from_coupling[c]) {
      fixed[c] = out.coupling[c].scale;
    } else {
      searched.push_back(c);
    }
  }
  if (searched.empty()) {
    consider(fixed);
  } else {
    // One factor for the other channels, half a decade apart over 1e-3 .. 1e3.
    for (int k = -6; k <= 6; ++k) {
      std::array<double, kNx> s = fixed;
      for (int c : searched) s[c] = std::pow(10.0, k / 2.0);
      consider(s);
    }
  }
  if (!std::isfinite(best.criterion)) {
    throw InputError(std::string("`init` auto: the equation-error regression failed at ") +
                     (searched.empty() ? "the `fit_speed_scale` scales of the rotor coupling"
                                       : "every candidate `fit_speed_scale` factor in 1e-3 .. 1e3") +
                     " (the last: " + last_error + ")");
  }
  // Then each channel alone: a golden-section search of log10(scale) within
  // half a decade either side (the criterion is smooth there; a grid as fine
  // would cost 4x the regressions).
  constexpr double kGolden = 0.6180339887498949;
  for (int c : searched) {
    const std::array<double, kNx> centre = best.scale;
    auto at = [&](double lg) {
      std::array<double, kNx> s = centre;
      s[c] = std::pow(10.0, lg);
      Candidate cand = Evaluate(logs, base, spec, options, s);
      ++out.candidates;
      const double value = cand.criterion;
      if (value < best.criterion) best = std::move(cand);
      return value;
    };
    double a = std::log10(centre[c]) - 0.5, b = std::log10(centre[c]) + 0.5;
    double x1 = b - kGolden * (b - a), x2 = a + kGolden * (b - a);
    double f1 = at(x1), f2 = at(x2);
    for (int it = 0; it < 6; ++it) {
      if (f1 < f2) {
        b = x2, x2 = x1, f2 = f1;
        x1 = b - kGolden * (b - a);
        f1 = at(x1);
      } else {
        a = x1, x1 = x2, f1 = f2;
        x2 = a + kGolden * (b - a);
        f2 = at(x2);
      }
    }
  }
  out.scale = best.scale;
  out.criterion = best.criterion;
  out.estimate = std::move(best.estimate);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace trms

// ---------------------------------------------------------------------------
// The fit's block (speed_scale_block.h)

namespace trms {

double SpeedScaleBlock::Factor(int c) const {
  for (size_t q = 0; q < channels.size(); ++q) {
    if (channels[q] == c) return std::exp(theta[q]);
  }
  return 1.0;
}

bool SpeedScaleBlock::Scales(const std::array<bool, kNx>& measured) const {
  for (int c : channels) {
    if (measured[c]) return true;
  }
  return false;
}

void SpeedScaleBlock::Init(const SpeedScaleInput& in, long measurements, long* dof) {
  if (!in.active()) return;
  channels = in.channels;
  start = in.start;
  theta.fill(0.0);
  *dof -= static_cast<long>(channels.size());
  if (*dof <= 0) {
    throw InputError("identify: " + std::to_string(measurements) +
                     " measurements for the parameters, initial states and `fit_speed_scale` "
                     "scales: too little data (give longer logs or fix parameters)");
  }
}

ceres::CostFunction* SpeedScaleBlock::Wrap(ceres::CostFunction* inner,
                                           const SegmentData& data) const {
  return new SpeedScaleSegmentCost(std::unique_ptr<ceres::CostFunction>(inner), data, channels);
}

void SpeedScaleBlock::ToModelUnits(double* state) const {
  for (int c : channels) state[c] *= Factor(c);
}

void SpeedScaleBlock::Collect(FitResult* res) const {
  for (LogEstimate& le : res->logs) {
    if (!Scales(le.channels)) continue;  // its segments are not wrapped: already rad/s
    for (StateVector& x : le.segment_states) ToModelUnits(x.data());
    if (!le.segment_states.empty()) le.x0 = le.segment_states.front();
  }
  for (int c : channels) {
    res->speed_scale_fitted[c] = true;
    res->speed_scale_start[c] = start[c];
    res->speed_scale[c] = start[c] * Factor(c);
    res->speed_scale_std_error[c] = std::numeric_limits<double>::quiet_NaN();
  }
}

void SpeedScaleBlock::StoreErrors(const OffsetInformation& info, size_t first,
                                  FitResult* res) const {
  // theta = log q: its standard error is relative.
  std::vector<std::string> weak;
  size_t q = first;
  for (int c : channels) {
    TRMS_DEMAND(q < info.std_error.size());
    res->speed_scale_determined[c] = info.determined[q];
    res->speed_scale_std_error[c] = res->speed_scale[c] * info.std_error[q];
    if (!info.determined[q]) weak.push_back(StateName(c));
    ++q;
  }
  if (!weak.empty()) res->warnings.push_back(UndeterminedSpeedScaleWarning(weak));
}

}  // namespace trms
