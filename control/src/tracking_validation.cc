#include "trms/tracking_validation.h"

#include "trms/lqr_hover.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <sstream>

#include "trms/controller.h"
#include "trms/errors.h"
#include "trms/io.h"
#include "trms/parallel.h"
#include "trms/plot.h"

namespace trms {

namespace {

constexpr const char* kErrorMetrics[] = {"rmse", "iae", "ise", "itae", "max_abs_error"};
constexpr const char* kInputMetrics[] = {"effort", "share_on_bound"};
constexpr const char* kCountMetrics[] = {"rescales", "saturations", "singular_f", "care_fallbacks"};
constexpr const char* kSuffix = "_after_transient";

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

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

std::string Fmt(double v, int prec = 4) {
  if (!std::isfinite(v)) return "n/a";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", prec, v);
  return buf;
}

Parameters NominalPlant(const Parameters& model, const Scenario& s, const ValidationOptions& o,
                        std::string* source) {
  if (o.plant) {
    *source = o.plant_source.empty() ? "--plant" : o.plant_source;
    return *o.plant;
  }
  if (s.plant) {
    *source = s.plant_path;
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
  if (monte_carlo < 0) return fail("--monte-carlo must be >= 0");
  if (monte_carlo > 0 && !distribution) {
    return fail("--monte-carlo needs --report-from FIT_REPORT.json (the plants' distribution)");
  }
  if (threads < 0) return fail("--threads must be >= 0");
  return closed_loop.IsValid(why);
}

std::optional<double> MetricValue(const RunSummary& run, const std::string& metric,
                                  const std::string& channel) {
  std::string base = metric;
  bool after = false;
  const std::string suffix = kSuffix;
  if (base.size() > suffix.size() && base.compare(base.size() - suffix.size(), suffix.size(),
                                                  suffix) == 0) {
    base = base.substr(0, base.size() - suffix.size());
    after = true;
  }
  const WindowMetrics& w = after ? run.metrics.after_transient : run.metrics.whole_run;
  for (const char* m : kErrorMetrics) {
    if (base != m) continue;
    const int c = OutputChannel(channel);
    if (c < 0) return std::nullopt;
    if (w.status != MetricsStatus::kOk || c >= static_cast<int>(w.channels.size())) return NAN;
    return ChannelValue(w.channels[c], base);
  }
  for (const char* m : kInputMetrics) {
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
  if (scenarios.empty()) throw InputError("validate: no scenario given (--scenario S.yaml)");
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
  // Controllers are built once here so a bad config fails before any run.
  MakeController(config, model);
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

  // The jobs: (scenario, plant index or -1 for nominal, controller 0 tested / 1 baseline).
  struct Job {
    size_t scenario;
    int plant;  // -1: nominal
    int controller;
  };
  std::vector<Job> jobs;
  const int nc = with_baseline ? 2 : 1;
  for (size_t s = 0; s < scenarios.size(); ++s) {
    for (int c = 0; c < nc; ++c) jobs.push_back({s, -1, c});
    for (int i = 0; i < options.monte_carlo; ++i) {
      for (int c = 0; c < nc; ++c) jobs.push_back({s, i, c});
    }
  }
  struct JobResult {
    ClosedLoopResult traces;
    RunSummary summary;
  };
  std::vector<JobResult> results(jobs.size());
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
    const ControllerConfig& cfg = job.controller == 0 ? config : baseline;
    std::unique_ptr<Controller> ctrl = MakeController(cfg, model);
    ClosedLoopResult r = RunClosedLoop(sc, plant, *ctrl, options.closed_loop);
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
    ControllerValidation& cv = job.controller == 0 ? sv.tested : sv.baseline;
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
        for (const char* base : kErrorMetrics) {
          for (const std::string suffix : {"", kSuffix}) {
            for (const char* ch : {"alpha_v", "alpha_h"}) {
              const auto v = MetricValue(rs, base + suffix, ch);
              if (v && std::isfinite(*v)) values[base + suffix][ch].push_back(*v);
            }
          }
        }
        for (const char* base : kInputMetrics) {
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

namespace {

nlohmann::json RunJson(const RunSummary& r) {
  nlohmann::json j;
  j["status"] = ClosedLoopStatusName(r.status);
  j["passed"] = r.passed;
  j["failure"] = r.status == ClosedLoopStatus::kSuccess ? nlohmann::json() : nlohmann::json(r.failure);
  j["failure_time"] = r.status == ClosedLoopStatus::kSuccess ? nlohmann::json() : Num(r.failure_time);
  j["threshold_failures"] = r.threshold_failures;
  const bool ok = r.status == ClosedLoopStatus::kSuccess;
  for (const char* base : kErrorMetrics) {
    for (const std::string suffix : {"", kSuffix}) {
      for (const char* ch : {"alpha_v", "alpha_h"}) {
        j[base + suffix][ch] = ok ? Num(*MetricValue(r, base + suffix, ch)) : nlohmann::json();
      }
    }
  }
  for (const char* base : kInputMetrics) {
    for (const std::string suffix : {"", kSuffix}) {
      for (const char* ch : {"tau_m", "tau_t"}) {
        j[base + suffix][ch] = ok ? Num(*MetricValue(r, base + suffix, ch)) : nlohmann::json();
      }
    }
  }
  for (const char* m : kCountMetrics) j["counts"][m] = *MetricValue(r, m, "total");
  j["counts"]["samples"] = r.counts.samples;
  j["counts"]["rescaled_samples"] = r.counts.rescaled_samples;
  j["counts"]["care_failures"] = r.counts.care_failures;
  j["counts"]["model_failures"] = r.counts.model_failures;
  j["R_range"]["R_1"] = {Num(r.R_low(0)), Num(r.R_high(0))};
  j["R_range"]["R_2"] = {Num(r.R_low(1)), Num(r.R_high(1))};
  j["step_time_s"]["median"] = Num(r.step_times.median);
  j["step_time_s"]["p99"] = Num(r.step_times.p99);
  j["step_time_s"]["max"] = Num(r.step_times.max);
  j["wall_time_s"] = Num(r.wall_time_s);
  return j;
}

nlohmann::json MonteCarloJson(const MonteCarloSummary& mc) {
  nlohmann::json j;
  j["runs"] = mc.runs;
  j["failures"] = mc.failures;
  j["passed"] = mc.passed;
  j["pass_rate"] = mc.runs > 0 ? Num(static_cast<double>(mc.passed) / mc.runs) : nlohmann::json();
  j["failure_causes"] = mc.failure_causes;
  for (const auto& [metric, chans] : mc.metrics) {
    for (const auto& [ch, d] : chans) {
      j["metrics"][metric][ch] = {{"count", d.count}, {"mean", Num(d.mean)},
                                  {"std", Num(d.stddev)}, {"median", Num(d.median)},
                                  {"p95", Num(d.p95)},  {"worst", Num(d.worst)},
                                  {"best", Num(d.min)}};
    }
  }
  return j;
}

}  // namespace

nlohmann::json ValidationReportToJson(const ValidationReport& report) {
  nlohmann::json j;
  j["model"] = report.model_source;
  j["controller"] = report.controller_source;
  j["controller_type"] = ControllerTypeName(report.config.type);
  j["baseline"] = report.options.baseline_source.empty() ? report.controller_source
                                                         : report.options.baseline_source;
  j["all_passed"] = report.all_passed;
  if (!report.baseline_failure.empty()) j["baseline_failure"] = report.baseline_failure;
  j["wall_time_s"] = report.wall_time_s;
  j["threads"] = report.threads;
  j["monte_carlo"] = report.options.monte_carlo;
  j["seed"] = report.options.seed;
  for (const auto& sv : report.scenarios) {
    nlohmann::json s;
    s["source"] = sv.scenario.source;
    s["plant"] = sv.plant_source;
    s["duration"] = sv.scenario.duration;
    s["transient"] = sv.scenario.transient;
    s["passed"] = sv.passed;
    for (const ControllerValidation* cv : {&sv.tested, &sv.baseline}) {
      if (cv->run.controller.empty()) continue;
      nlohmann::json c = RunJson(cv->run);
      if (cv->monte_carlo) c["monte_carlo"] = MonteCarloJson(*cv->monte_carlo);
      s[cv->run.controller] = c;
    }
    nlohmann::json th = nlohmann::json::array();
    for (const auto& t : sv.scenario.thresholds) {
      th.push_back({{"metric", t.metric}, {"channel", t.channel}, {"bound", t.bound}});
    }
    s["thresholds"] = th;
    j["scenarios"][sv.scenario.name] = s;
  }
  return j;
}

namespace {

std::string Rel(const std::string& path) { return std::filesystem::path(path).filename().string(); }

void WriteEnvelope(const std::string& path, const MonteCarloSummary& mc) {
  std::ostringstream out;
  out << "t,alpha_v_min,alpha_v_max,alpha_h_min,alpha_h_max\n";
  char buf[160];
  for (size_t k = 0; k < mc.t.size(); ++k) {
    std::snprintf(buf, sizeof buf, "%.6g,%.9g,%.9g,%.9g,%.9g\n", mc.t[k], mc.y_min[k](0),
                  mc.y_max[k](0), mc.y_min[k](1), mc.y_max[k](1));
    out << buf;
  }
  WriteFileAtomically(path, out.str());
}

}  // namespace

std::vector<std::string> WriteValidationOutputs(const ValidationReport& report,
                                                const std::string& out_dir, bool plots) {
  namespace fs = std::filesystem;
  MakeDirectories(out_dir);
  std::vector<std::string> written;
  auto file = [&](const std::string& name) { return (fs::path(out_dir) / name).string(); };
  const bool can_plot = plots && GnuplotAvailable();
  std::ostringstream md;
  md << "# trms validate\n\n";
  md << "Model `" << report.model_source << "`, controller `" << report.controller_source << "` ("
     << ControllerTypeName(report.config.type) << "), baseline `lqr_hover` on the weights of `"
     << (report.options.baseline_source.empty() ? report.controller_source
                                                : report.options.baseline_source)
     << "` with the same input bounds. "
     << "Verdict: **" << (report.all_passed ? "PASS" : "FAIL") << "**. Wall time "
     << Fmt(report.wall_time_s, 3) << " s on " << report.threads << " thread(s).\n\n";
  if (!report.baseline_failure.empty()) {
    md << "**Baseline failed**: " << report.baseline_failure << " (no baseline runs).\n\n";
  }
  md << "| scenario | controller | status | RMSE α_v [rad] | RMSE α_h [rad] | after transient α_v | "
        "after transient α_h | max abs error after transient α_v / α_h | effort τ_m / τ_t [N²m²s] | on bound τ_m / τ_t "
        "| rescales | saturations | singular F | CARE fallbacks | step median / p99 [µs] | verdict |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& sv : report.scenarios) {
    for (const ControllerValidation* cv : {&sv.tested, &sv.baseline}) {
      const RunSummary& r = cv->run;
      if (r.controller.empty()) continue;
      auto m = [&](const char* metric, const char* ch) { return Fmt(*MetricValue(r, metric, ch)); };
      const bool ok = r.status == ClosedLoopStatus::kSuccess;
      md << "| " << sv.scenario.name << " | " << r.controller << " | "
         << (ok ? "ok" : std::string(ClosedLoopStatusName(r.status)) + " at " + Fmt(r.failure_time, 4) + " s")
         << " | " << (ok ? m("rmse", "alpha_v") : "—") << " | " << (ok ? m("rmse", "alpha_h") : "—")
         << " | " << (ok ? m("rmse_after_transient", "alpha_v") : "—") << " | "
         << (ok ? m("rmse_after_transient", "alpha_h") : "—") << " | "
         << (ok ? m("max_abs_error_after_transient", "alpha_v") + " / " +
                      m("max_abs_error_after_transient", "alpha_h")
                : "—")
         << " | " << (ok ? m("effort", "tau_m") + " / " + m("effort", "tau_t") : "—") << " | "
         << (ok ? m("share_on_bound", "tau_m") + " / " + m("share_on_bound", "tau_t") : "—")
         << " | " << r.counts.rescales << " | " << r.counts.saturations << " | "
         << r.counts.singular_f << " | " << r.counts.care_fallbacks << " | "
         << Fmt(r.step_times.median * 1e6, 3) << " / " << Fmt(r.step_times.p99 * 1e6, 3) << " | "
         << (r.passed ? "pass" : "**fail**") << " |\n";
    }
  }
  md << "\n";
  for (const auto& sv : report.scenarios) {
    const std::string& name = sv.scenario.name;
    md << "## " << name << "\n\n";
    md << "Scenario `" << sv.scenario.source << "`, plant: " << sv.plant_source << ", "
       << Fmt(sv.scenario.duration) << " s, transient " << Fmt(sv.scenario.transient) << " s.\n\n";
    std::vector<std::pair<std::string, const ClosedLoopResult*>> traces;
    for (const ControllerValidation* cv : {&sv.tested, &sv.baseline}) {
      if (cv->run.controller.empty()) continue;
      const std::string path = file("traces_" + name + "_" + cv->run.controller + ".csv");
      WriteTraces(path, cv->traces);
      written.push_back(path);
      traces.emplace_back(path, &cv->traces);
      if (!cv->run.passed) {
        md << "- " << cv->run.controller << " failed: ";
        for (const auto& f : cv->run.threshold_failures) md << f << "; ";
        md << "\n";
      }
      if (cv->monte_carlo) {
        const MonteCarloSummary& mc = *cv->monte_carlo;
        md << "- " << cv->run.controller << " Monte-Carlo over " << mc.runs << " plants: "
           << mc.passed << " passed, " << mc.failures << " failed runs";
        const auto it = mc.metrics.find("rmse_after_transient");
        if (it != mc.metrics.end()) {
          for (const char* ch : {"alpha_v", "alpha_h"}) {
            const auto jt = it->second.find(ch);
            if (jt == it->second.end()) continue;
            md << "; RMSE after transient " << ch << " mean " << Fmt(jt->second.mean) << ", p95 "
               << Fmt(jt->second.p95) << ", worst " << Fmt(jt->second.worst);
          }
        }
        md << "\n";
        if (!mc.t.empty()) {
          const std::string env = file("montecarlo_" + name + "_" + cv->run.controller + ".csv");
          WriteEnvelope(env, mc);
          written.push_back(env);
        }
      }
    }
    md << "\n";
    if (!can_plot || traces.empty()) continue;
    const std::string first = traces.front().first;
    auto col = [&](const std::string& csv, const char* c) { return CsvColumn(csv, c); };
    // Renders `fig` as <scenario>_<suffix>.png and embeds it in report.md.
    auto emit = [&](const Figure& fig, const char* suffix, const char* label) {
      const std::string png = file(name + "_" + suffix + ".png");
      RenderFigure(fig, png);
      written.push_back(png);
      md << "![" << name << " " << label << "](" << Rel(png) << ")\n\n";
    };
    // References and outputs (the paper's Fig. 4 / Fig. 5).
    {
      Figure fig;
      fig.title = name + ": references and outputs";
      for (int ch = 0; ch < 2; ++ch) {
        const char* out = ch == 0 ? "alpha_v" : "alpha_h";
        PlotPanel p;
        p.ylabel = std::string(out) + " [rad]";
        p.lines.push_back({first, 1, col(first, ch == 0 ? "w_alpha_v" : "w_alpha_h"), "reference",
                           "lines lw 2 dt 2 lc rgb 'black'", ""});
        for (const auto& [csv, tr] : traces) {
          p.lines.push_back({csv, 1, col(csv, out), tr->controller, "lines", ""});
        }
        fig.panels.push_back(p);
      }
      emit(fig, "tracking", "tracking");
    }
    // Tracking errors.
    {
      Figure fig;
      fig.title = name + ": tracking errors w - y";
      for (int ch = 0; ch < 2; ++ch) {
        const char* out = ch == 0 ? "alpha_v" : "alpha_h";
        PlotPanel p;
        p.ylabel = std::string("e_") + out + " [rad]";
        for (const auto& [csv, tr] : traces) {
          const int w = col(csv, ch == 0 ? "w_alpha_v" : "w_alpha_h"), y = col(csv, out);
          p.lines.push_back({csv, 1, 2, tr->controller, "lines",
                             "1:($" + std::to_string(w) + "-$" + std::to_string(y) + ")"});
        }
        p.hlines = {0.0};
        fig.panels.push_back(p);
      }
      emit(fig, "errors", "errors");
    }
    // Inputs with their bounds, and R.
    {
      Figure fig;
      fig.title = name + ": inputs (bounds dotted) and R of the adaptive controller";
      for (int ch = 0; ch < 2; ++ch) {
        const char* in = ch == 0 ? "tau_m" : "tau_t";
        PlotPanel p;
        p.ylabel = std::string(in) + " [N m]";
        for (const auto& [csv, tr] : traces) {
          p.lines.push_back({csv, 1, col(csv, in), tr->controller, "lines", ""});
        }
        p.hlines = {report.config.u_min(ch), report.config.u_max(ch)};
        fig.panels.push_back(p);
      }
      PlotPanel pr;
      pr.ylabel = "R diagonal";
      pr.log_y = true;
      const auto& [csv0, tr0] = traces.front();
      pr.lines.push_back({csv0, 1, col(csv0, "R_1"), tr0->controller + " R_1", "lines", ""});
      pr.lines.push_back({csv0, 1, col(csv0, "R_2"), tr0->controller + " R_2", "lines", ""});
      fig.panels.push_back(pr);
      emit(fig, "inputs", "inputs");
    }
    // Monte-Carlo envelopes.
    if (sv.tested.monte_carlo && !sv.tested.monte_carlo->t.empty()) {
      Figure fig;
      fig.title = name + ": Monte-Carlo output envelopes (min-max over the drawn plants)";
      for (int ch = 0; ch < 2; ++ch) {
        const char* out = ch == 0 ? "alpha_v" : "alpha_h";
        PlotPanel p;
        p.ylabel = std::string(out) + " [rad]";
        for (const ControllerValidation* cv : {&sv.tested, &sv.baseline}) {
          if (!cv->monte_carlo || cv->monte_carlo->t.empty()) continue;
          const std::string env = file("montecarlo_" + name + "_" + cv->run.controller + ".csv");
          const int lo = 2 + 2 * ch;
          p.lines.push_back({env, 1, 2, cv->run.controller + " envelope",
                             "filledcurves fs transparent solid 0.3 noborder",
                             "1:" + std::to_string(lo) + ":" + std::to_string(lo + 1)});
        }
        p.lines.push_back({first, 1, col(first, ch == 0 ? "w_alpha_v" : "w_alpha_h"),
                           "reference", "lines lw 2 dt 2 lc rgb 'black'", ""});
        fig.panels.push_back(p);
      }
      emit(fig, "montecarlo", "Monte-Carlo");
    }
  }
  if (plots && !can_plot) md << "(gnuplot not found: no plots were made)\n";
  const std::string json_path = file("report.json");
  WriteFileAtomically(json_path, ValidationReportToJson(report).dump(2) + "\n");
  written.push_back(json_path);
  const std::string md_path = file("report.md");
  WriteFileAtomically(md_path, md.str());
  written.push_back(md_path);
  return written;
}

}  // namespace trms
