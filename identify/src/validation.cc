#include "trms/validation.h"

#include <cmath>
#include <limits>

namespace trms {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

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

double Rmse(const std::vector<double>& y, const std::vector<double>& y_sim) {
  if (y.empty() || y.size() != y_sim.size()) return kNaN;
  double err = 0;
  for (size_t k = 0; k < y.size(); ++k) err += (y[k] - y_sim[k]) * (y[k] - y_sim[k]);
  return std::sqrt(err / static_cast<double>(y.size()));
}

LogValidation ValidateOnLog(const std::string& name, const Log& log, const Parameters& params,
                            const StateVector& x0, const std::array<bool, kNx>& channels,
                            const SimulatorOptions& options) {
  LogValidation v;
  v.name = name;
  v.x0 = x0;
  v.simulation = Simulate(params, x0, log.t, log.u, log.d, DisturbanceFn(), options);
  if (!v.simulation.outcome.ok()) return v;
  for (int c = 0; c < kNx; ++c) {
    if (!channels[c] || !log.measured[c]) continue;
    std::vector<double> y(log.size()), ys(log.size());
    for (size_t k = 0; k < log.size(); ++k) {
      y[k] = log.x[k](c);
      ys[k] = v.simulation.x[k](c);
    }
    v.scores.push_back({c, FitPercent(y, ys), Rmse(y, ys)});
  }
  return v;
}

}  // namespace trms
