#include "trms/recorded_validation.h"

#include <algorithm>
#include <cmath>

#include "trms/errors.h"
#include "trms/io.h"

namespace trms {

namespace {

bool LogDetermines(const std::string& metric) {
  for (const auto& [m, ch] : RecordedMetricNames()) {
    if (m == metric) return true;
  }
  return false;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> RecordedMetricNames() {
  std::vector<std::pair<std::string, std::string>> out;
  for (const std::string suffix : {"", kAfterTransientSuffix}) {
    for (const char* base : kErrorMetricNames) {
      for (const char* ch : {"alpha_v", "alpha_h"}) out.push_back({base + suffix, ch});
    }
    for (const char* base : kInputMetricNames) {
      for (const char* ch : {"tau_m", "tau_t"}) out.push_back({base + suffix, ch});
    }
  }
  return out;
}

ClosedLoopResult TracesFromLog(const Scenario& s, const Log& log) {
  if (!log.measured[0] || !log.measured[1]) {
    std::string missing = !log.measured[0] ? "alpha_v" : "";
    if (!log.measured[1]) missing += std::string(missing.empty() ? "" : " and ") + "alpha_h";
    throw InputError(log.source + ": no " + missing + " column: a recorded run needs the " +
                     "outputs alpha_v and alpha_h [rad] (the tracked angles)");
  }
  if (log.size() < 2) throw InputError(log.source + ": fewer than 2 rows");
  const double tol = 1e-9 * std::max(1.0, s.duration);
  if (log.t.front() < -tol || log.t.back() > s.duration + tol) {
    throw InputError(log.source + ": times " + FormatDouble(log.t.front()) + " .. " +
                     FormatDouble(log.t.back()) + " s leave scenario '" + s.name + "' (" +
                     s.source + ": 0 .. " + FormatDouble(s.duration) +
                     " s): the log must be a run of that scenario, its time from the scenario's "
                     "start");
  }
  ClosedLoopResult r;
  r.scenario = s.name;
  r.controller = "recorded";
  r.delta = log.t[1] - log.t[0];
  r.transient = s.transient;
  r.input = log.input;
  const size_t n = log.size();
  r.t = log.t;
  r.u = log.u;
  r.x = log.x;
  r.x_measured = log.x;
  for (size_t k = 0; k < n; ++k) {
    r.w.push_back(s.Reference(log.t[k]));
    r.y.push_back(OutputVector(log.x[k](0), log.x[k](1)));
    r.d.push_back(log.has_disturbance ? log.d[k] : s.Disturbance(log.t[k]));
  }
  // No controller internals in a log: R, events and rescales are zero.
  r.R.assign(n, Eigen::Vector2d::Zero());
  r.events.assign(n, 0);
  r.rescales.assign(n, 0);
  r.counts.samples = static_cast<long>(n);
  return r;
}

RecordedValidation ValidateRecorded(const Scenario& scenario, const ControllerConfig& config,
                                    const Log& log, const RunSummary& simulated) {
  RecordedValidation v;
  v.source = log.source;
  v.origin = log.origin;
  v.scenario = scenario.name;
  v.traces = TracesFromLog(scenario, log);
  // Thresholds on what a log determines; the rest are listed, not checked.
  Scenario checked = scenario;
  checked.thresholds.clear();
  for (const Threshold& th : scenario.thresholds) {
    if (LogDetermines(th.metric)) {
      checked.thresholds.push_back(th);
    } else {
      v.unchecked_thresholds.push_back(th.metric + "." + th.channel + " <= " +
                                       FormatDouble(th.bound) + " (not in a log)");
    }
  }
  v.run = SummarizeRun(checked, config, v.traces);
  v.run.controller = "recorded";
  v.simulated = simulated;
  v.passed = v.run.passed;
  const bool sim_ok = simulated.status == ClosedLoopStatus::kSuccess;
  for (const auto& [metric, channel] : RecordedMetricNames()) {
    MetricGap g;
    g.metric = metric;
    g.channel = channel;
    g.recorded = *MetricValue(v.run, metric, channel);
    g.simulated = sim_ok ? *MetricValue(simulated, metric, channel) : NAN;
    g.gap = g.recorded - g.simulated;
    v.gaps.push_back(g);
  }
  return v;
}

}  // namespace trms
