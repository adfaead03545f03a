#include "trms/tracking_validation.h"

#include "trms/lqr_hover.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>

#include "trms/controller.h"
#include "trms/errors.h"
#include "trms/parallel.h"

namespace trms {

namespace {

int OutputChannel(const std::string& c) {
  if (c == "alpha_v") return 0;
  if (c == "alpha_h") return 1;
  return -1;
}
int InputChannel(const std::string& c) {
  if (c == "tau_m") return 0;
  if (c == "tau_t") return 1;
  return -1;
}

double ChannelValue(const ChannelMetrics& m, const std::string& base) {
  if (base == "rmse") return m.rmse;
  if (base == "iae") return m.iae;
  if (base == "ise") return m.ise;
  if (base == "itae") return m.itae;
  return m.max_abs_error;
}

std::string Fmt(double v, int prec = 4) {
  if (!std::isfinite(v)) return "n/a";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", prec, v);
  return buf;
}

Parameters NominalPlant(const Parameters& model, const Scenario& s, const ValidationOptions& o,
                        std::string* source) {
  const std::string model_source = "the controller's model";
  if (o.plant) {
    *source = o.plant_source.empty() ? "options.plant" : o.plant_source;
    CheckSameInput(model, model_source, *o.plant, *source);
    return *o.plant;
  }
  if (s.plant) {
    *source = s.plant_path;
    CheckSameInput(model, model_source, *s.plant, *source);
    return *s.plant;
  }
  *source = "model";
  return model;
}

}  // namespace

bool ValidationOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (monte_carlo < 0) return fail("`monte_carlo` must be >= 0");
  if (monte_carlo > 0 && !distribution) {
    return fail("`monte_carlo` needs `distribution` (the plants' distribution, from an identification report)");
  }
  if (threads < 0) return fail("`threads` must be >= 0");
  return closed_loop.IsValid(why);
}

std::optional<double> MetricValue(const RunSummary& run, const std::string& metric,
                                  const std::string& channel) {
  std::string base = metric;
  bool after = false;
  const std::string suffix = kAfterTransientSuffix;
  if (base.size() > suffix.size() && base.compare(base.size() - suffix.size(), suffix.size(),
                                                  suffix) == 0) {
    base = base.substr(0, base.size() - suffix.size());
    after = true;
  }
  const WindowMetrics& w = after ? run.metrics.after_transient : run.metrics.whole_run;
  for (const char* m : kErrorMetricNames) {
    if (base != m) continue;
    const int c = OutputChannel(channel);
    if (c < 0) return std::nullopt;
    if (w.status != MetricsStatus::kOk || c >= static_cast<int>(w.channels.size())) return NAN;
    return ChannelValue(w.channels[c], base);
  }
  for (const char* m : kInputMetricNames) {
    if (base != m) continue;
    const int c = InputChannel(channel);
    if (c < 0) return std::nullopt;
    if (w.status != MetricsStatus::kOk || c >= static_cast<int>(w.inputs.size())) return NAN;
    return base == "effort" ? w.inputs[c].effort : w.inputs[c].share_on_bound;
  }
  if (after) return std::nullopt;
  if (channel == "total") {
    if (metric == "rescales") return static_cast<double>(run.counts.rescales);
    if (metric == "saturations") return static_cast<double>(run.counts.saturations);
    if (metric == "singular_f") return static_cast<double>(run.counts.singular_f);
    if (metric == "care_fallbacks") return static_cast<double>(run.counts.care_fallbacks);
  }
  if (metric == "step_time") {
    if (channel == "median") return run.step_times.median;
    if (channel == "p99") return run.step_times.p99;
    if (channel == "max") return run.step_times.max;
  }
  return std::nullopt;
}

void CheckThresholdNames(const Scenario& scenario) {
  RunSummary probe;
  for (const Threshold& th : scenario.thresholds) {
    if (!MetricValue(probe, th.metric, th.channel)) {
      throw InputError(th.where + ": thresholds: unknown metric/channel '" + th.metric + "." +
                       th.channel + "' (metrics: rmse, iae, ise, itae, max_abs_error on alpha_v, "
                       "alpha_h; effort, share_on_bound on tau_m, tau_t; each also with "
                       "_after_transient; rescales, saturations, singular_f, care_fallbacks on "
                       "total; step_time on median, p99, max)");
    }
  }
}

RunSummary SummarizeRun(const Scenario& scenario, const ControllerConfig& config,
                        const ClosedLoopResult& r) {
  RunSummary s;
  s.controller = r.controller;
  s.status = r.status;
  s.failure = r.message;
  s.failure_time = r.failure_time;
  s.counts = r.counts;
  s.wall_time_s = r.wall_time_s;
  const size_t n = r.size();
  if (n > 0) {
    Eigen::VectorXd t(n);
    Eigen::MatrixXd e(n, kNy), u(n, kNu);
    for (size_t k = 0; k < n; ++k) {
      t(k) = r.t[k];
      e.row(k) = (r.w[k] - r.y[k]).transpose();
      u.row(k) = r.u[k].transpose();
    }
    s.metrics = ComputeTrackingMetrics(t, e, u, config.u_min, config.u_max, scenario.transient);
    s.R_low = r.R[0];
    s.R_high = r.R[0];
    for (const auto& R : r.R) {
      s.R_low = s.R_low.cwiseMin(R);
      s.R_high = s.R_high.cwiseMax(R);
    }
    s.step_times = SummarizeStepTimes(r.step_time_s);
  }
  if (!r.x_hat.empty()) {
    const StateVector e = EstimationRmse(r, scenario.transient);
    if (e.allFinite()) {
      s.has_estimate = true;
      s.estimation_rmse = e;
    }
  }
  s.passed = r.ok();
  if (!r.ok()) s.threshold_failures.push_back("run failed: " + r.message);
  for (const Threshold& th : scenario.thresholds) {
    const std::optional<double> v = MetricValue(s, th.metric, th.channel);
    const double value = v ? *v : NAN;
    if (!(value <= th.bound)) {
      s.passed = false;
      if (r.ok()) {
        s.threshold_failures.push_back(th.metric + "." + th.channel + " = " + Fmt(value) + " > " +
                                       Fmt(th.bound));
      }
    }
  }
  return s;
}

ValidationReport RunValidation(const Parameters& model, const ControllerConfig& config,
                               const std::vector<Scenario>& scenarios,
                               const ValidationOptions& options,
                               const ValidationProgress& progress) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  if (scenarios.empty()) throw InputError("`scenarios`: no scenario given");
  for (const auto& s : scenarios) CheckThresholdNames(s);
  const auto start = std::chrono::steady_clock::now();
  ValidationReport report;
  report.config = config;
  report.options = options;
  report.threads = ResolveThreads(options.threads);
  bool with_baseline = config.type != ControllerType::kLqrHover;
  ControllerConfig baseline = options.baseline ? *options.baseline : config;
  baseline.type = ControllerType::kLqrHover;
  baseline.u_min = config.u_min;
  baseline.u_max = config.u_max;
  // The tested controller per scenario: with options.estimator on the
  // scenarios that measure only some channels.
  std::vector<ControllerConfig> tested(scenarios.size(), config);
  bool estimator_used = false;
  ControllerConfig measured = config;
  if (options.estimator) {
    measured.estimator = *options.estimator;
    std::string why;
    if (!measured.IsValid(&why)) {
      throw InputError("`estimator`" +
                       (options.estimator_source.empty() ? "" : " (" + options.estimator_source + ")") +
                       ": " + why);
    }
    for (size_t s = 0; s < scenarios.size(); ++s) {
      if (scenarios[s].measurement.enabled) {
        tested[s] = measured;
        estimator_used = true;
      }
    }
  }
  // Controllers are built once here so a bad config fails before any run
  // (the tested one, and the one with options.estimator if a scenario uses
  // it: every measured scenario gets the same).
  MakeController(config, model);
  if (estimator_used) MakeController(measured, model);
  if (with_baseline) {
    try {
      MakeController(baseline, model);
    } catch (const LqrHoverNoCareSolution& e) {
      // Valid weights without a design: the tested controller still runs.
      report.baseline_failure =
          std::string(e.what()) + " for the weights of " +
          (options.baseline_source.empty() ? std::string("the controller") : options.baseline_source);
      with_baseline = false;
    }
  }

  // The paper's algorithm beside a tested rh_lqr in another reference mode.
  const bool with_paper = config.type == ControllerType::kRhLqr &&
                          config.reference_mode != ReferenceMode::kPaper;
  auto paper_of = [](ControllerConfig c) {
    c.reference_mode = ReferenceMode::kPaper;
    return c;
  };
  // The full-state controller beside one with an estimator.
  ControllerConfig full_state = config;
  full_state.estimator = EstimatorConfig();

  // The jobs: (scenario, plant index or -1 for nominal, controller 0 tested /
  // 1 baseline / 2 paper / 3 full state).
  struct Job {
    size_t scenario;
    int plant;  // -1: nominal
    int controller;
  };
  std::vector<Job> jobs;
  const int nc = with_baseline ? 2 : 1;
  for (size_t s = 0; s < scenarios.size(); ++s) {
    for (int c = 0; c < nc; ++c) jobs.push_back({s, -1, c});
    if (with_paper) jobs.push_back({s, -1, 2});
    if (tested[s].estimator.enabled() && scenarios[s].measurement.enabled) jobs.push_back({s, -1, 3});
    for (int i = 0; i < options.monte_carlo; ++i) {
      for (int c = 0; c < nc; ++c) jobs.push_back({s, i, c});
    }
  }
  struct JobResult {
    ClosedLoopResult traces;
    RunSummary summary;
  };
  std::vector<JobResult> results(jobs.size());
  if (options.distribution) {
    CheckSameInput(model, "the controller's model", options.distribution->estimate,
                   options.distribution->source);
  }
  std::vector<std::string> plant_sources(scenarios.size());
  std::vector<Parameters> nominal;
  for (size_t s = 0; s < scenarios.size(); ++s) {
    nominal.push_back(
        scenarios[s].PlantFrom(NominalPlant(model, scenarios[s], options, &plant_sources[s])));
    if (!scenarios[s].plant_scale.empty()) plant_sources[s] += " x plant_scale";
  }
  std::mutex progress_mutex;
  int done = 0;
  ParallelFor(jobs.size(), options.threads, [&](size_t j) {
    const Job& job = jobs[j];
    const Scenario& sc = scenarios[job.scenario];
    const Parameters plant =
        job.plant < 0 ? nominal[job.scenario]
                      : sc.PlantFrom(DrawPlant(*options.distribution, options.seed,
                                               static_cast<uint64_t>(job.plant))
                                         .params);
    const ControllerConfig cfg = job.controller == 0   ? tested[job.scenario]
                                 : job.controller == 1 ? baseline
                                 : job.controller == 2 ? paper_of(tested[job.scenario])
                                                       : full_state;
    std::unique_ptr<Controller> ctrl = MakeController(cfg, model);
    ClosedLoopResult r = RunClosedLoop(sc, plant, *ctrl, options.closed_loop);
    if (job.controller == 2) r.controller = kPaperControllerName;
    if (job.controller == 3) r.controller = kFullStateControllerName;
    results[j].summary = SummarizeRun(sc, cfg, r);
    const bool keep = job.plant < 0 || options.keep_monte_carlo_traces;
    if (keep) {
      results[j].traces = std::move(r);
    } else {
      // The envelope needs only the outputs.
      results[j].traces.t = std::move(r.t);
      results[j].traces.y = std::move(r.y);
      results[j].traces.status = r.status;
      results[j].traces.message = r.message;
    }
    if (progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      progress(++done, static_cast<int>(jobs.size()));
    }
  });

  // Assemble per scenario, in job order (deterministic).
  report.scenarios.resize(scenarios.size());
  for (size_t s = 0; s < scenarios.size(); ++s) {
    report.scenarios[s].scenario = scenarios[s];
    report.scenarios[s].plant_source = plant_sources[s];
  }
  for (size_t j = 0; j < jobs.size(); ++j) {
    const Job& job = jobs[j];
    ScenarioValidation& sv = report.scenarios[job.scenario];
    ControllerValidation& cv = job.controller == 0   ? sv.tested
                               : job.controller == 1 ? sv.baseline
                               : job.controller == 2 ? sv.paper
                                                     : sv.full_state;
    if (job.plant < 0) {
      cv.traces = std::move(results[j].traces);
      cv.run = results[j].summary;
      continue;
    }
    if (!cv.monte_carlo) cv.monte_carlo.emplace();
    MonteCarloSummary& mc = *cv.monte_carlo;
    ++mc.runs;
    const RunSummary& rs = results[j].summary;
    if (rs.status != ClosedLoopStatus::kSuccess) {
      ++mc.failures;
      mc.failure_causes.push_back("plant " + std::to_string(job.plant) + ": " + rs.failure);
    }
    if (rs.passed) ++mc.passed;
    const ClosedLoopResult& tr = results[j].traces;
    if (tr.ok()) {
      if (mc.t.empty()) {
        mc.t = tr.t;
        mc.y_min = tr.y;
        mc.y_max = tr.y;
      } else {
        const size_t n = std::min(mc.t.size(), tr.y.size());
        for (size_t k = 0; k < n; ++k) {
          mc.y_min[k] = mc.y_min[k].cwiseMin(tr.y[k]);
          mc.y_max[k] = mc.y_max[k].cwiseMax(tr.y[k]);
        }
      }
    }
  }
  // Distributions of every metric over the successful Monte-Carlo runs.
  for (size_t s = 0; s < scenarios.size(); ++s) {
    for (int c = 0; c < nc; ++c) {
      ControllerValidation& cv = c == 0 ? report.scenarios[s].tested : report.scenarios[s].baseline;
      if (!cv.monte_carlo) continue;
      std::map<std::string, std::map<std::string, std::vector<double>>> values;
      for (size_t j = 0; j < jobs.size(); ++j) {
        if (jobs[j].scenario != s || jobs[j].controller != c || jobs[j].plant < 0) continue;
        const RunSummary& rs = results[j].summary;
        if (rs.status != ClosedLoopStatus::kSuccess) continue;
        for (const char* base : kErrorMetricNames) {
          for (const std::string suffix : {"", kAfterTransientSuffix}) {
            for (const char* ch : {"alpha_v", "alpha_h"}) {
              const auto v = MetricValue(rs, base + suffix, ch);
              if (v && std::isfinite(*v)) values[base + suffix][ch].push_back(*v);
            }
          }
        }
        for (const char* base : kInputMetricNames) {
          for (const char* ch : {"tau_m", "tau_t"}) {
            const auto v = MetricValue(rs, base, ch);
            if (v && std::isfinite(*v)) values[base][ch].push_back(*v);
          }
        }
      }
      for (const auto& [metric, chans] : values) {
        for (const auto& [ch, vals] : chans) {
          cv.monte_carlo->metrics[metric][ch] = SummarizeDistribution(vals, true);
        }
      }
    }
  }
  report.all_passed = report.baseline_failure.empty();
  for (auto& sv : report.scenarios) {
    sv.passed = sv.tested.run.passed;
    report.all_passed = report.all_passed && sv.passed;
  }
  report.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace trms
