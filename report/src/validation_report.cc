#include "trms/validation_report.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "trms/io.h"
#include "trms/plot.h"

namespace trms {

namespace {

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

std::string Fmt(double v, int prec = 4) {
  if (!std::isfinite(v)) return "n/a";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", prec, v);
  return buf;
}

}  // namespace

namespace {

nlohmann::json RunJson(const RunSummary& r) {
  nlohmann::json j;
  j["status"] = ClosedLoopStatusName(r.status);
  j["passed"] = r.passed;
  j["failure"] = r.status == ClosedLoopStatus::kSuccess ? nlohmann::json() : nlohmann::json(r.failure);
  j["failure_time"] = r.status == ClosedLoopStatus::kSuccess ? nlohmann::json() : Num(r.failure_time);
  j["threshold_failures"] = r.threshold_failures;
  const bool ok = r.status == ClosedLoopStatus::kSuccess;
  for (const char* base : kErrorMetricNames) {
    for (const std::string suffix : {"", kAfterTransientSuffix}) {
      for (const char* ch : {"alpha_v", "alpha_h"}) {
        j[base + suffix][ch] = ok ? Num(*MetricValue(r, base + suffix, ch)) : nlohmann::json();
      }
    }
  }
  for (const char* base : kInputMetricNames) {
    for (const std::string suffix : {"", kAfterTransientSuffix}) {
      for (const char* ch : {"tau_m", "tau_t"}) {
        j[base + suffix][ch] = ok ? Num(*MetricValue(r, base + suffix, ch)) : nlohmann::json();
      }
    }
  }
  for (const char* m : kCountMetricNames) j["counts"][m] = *MetricValue(r, m, "total");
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
  if (r.has_estimate) {
    for (int i = 0; i < kNx; ++i) j["estimation_rmse"][StateName(i)] = Num(r.estimation_rmse(i));
  }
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
  if (!report.options.estimator_source.empty()) j["estimator"] = report.options.estimator_source;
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
    for (const ControllerValidation* cv : {&sv.tested, &sv.full_state, &sv.paper, &sv.baseline}) {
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

nlohmann::json RecordedValidationToJson(const RecordedValidation& r) {
  nlohmann::json j;
  j["source"] = r.source;
  nlohmann::json origin = {{"format", r.origin.format}};
  if (r.origin.format == "mat") {
    origin["version"] = r.origin.version;
    nlohmann::json vars = nlohmann::json::object();
    for (const auto& [column, variable] : r.origin.variables) vars[column] = variable;
    origin["variables"] = vars;
  }
  j["origin"] = origin;
  j["scenario"] = r.scenario;
  j["rows"] = r.traces.size();
  j["t_begin"] = r.traces.t.empty() ? nlohmann::json() : Num(r.traces.t.front());
  j["t_end"] = r.traces.t.empty() ? nlohmann::json() : Num(r.traces.t.back());
  j["passed"] = r.passed;
  j["threshold_failures"] = r.run.threshold_failures;
  j["unchecked_thresholds"] = r.unchecked_thresholds;
  j["simulated_status"] = ClosedLoopStatusName(r.simulated.status);
  j["gap_definition"] = "recorded - simulated";
  nlohmann::json metrics = nlohmann::json::object(), simulated = metrics, gap = metrics;
  for (const MetricGap& g : r.gaps) {
    metrics[g.metric][g.channel] = Num(g.recorded);
    simulated[g.metric][g.channel] = Num(g.simulated);
    gap[g.metric][g.channel] = Num(g.gap);
  }
  j["metrics"] = metrics;
  j["simulated"] = simulated;
  j["gap"] = gap;
  return j;
}

namespace {

// report.md's section of a recorded run.
void RecordedMarkdown(const RecordedValidation& r, std::ostringstream& md) {
  md << "## Recorded run: " << r.scenario << "\n\n";
  md << "Log `" << r.source << "` (" << r.origin.format
     << (r.origin.format == "mat" ? " v" + r.origin.version : std::string()) << ", "
     << r.traces.size() << " rows, " << Fmt(r.traces.t.front(), 6) << " .. "
     << Fmt(r.traces.t.back(), 6) << " s), references from the scenario at the log's times. "
     << "Verdict of the log: **" << (r.passed ? "pass" : "fail") << "**";
  for (const auto& f : r.run.threshold_failures) md << "; " << f;
  for (const auto& u : r.unchecked_thresholds) md << "; unchecked: " << u;
  md << ".\n\n| metric | channel | recorded | simulated | gap (recorded - simulated) |\n"
        "|---|---|---|---|---|\n";
  for (const MetricGap& g : r.gaps) {
    md << "| " << g.metric << " | " << g.channel << " | " << Fmt(g.recorded) << " | "
       << Fmt(g.simulated) << " | " << Fmt(g.gap) << " |\n";
  }
  md << "\n";
}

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
                                                const std::string& out_dir, bool plots,
                                                const RecordedValidation* recorded) {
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
     << "` with the same input bounds"
     << (report.config.type == ControllerType::kRhLqr &&
                 report.config.reference_mode != ReferenceMode::kPaper
             ? std::string(", and `rh_lqr_paper`: the same controller file in `reference_mode: "
                           "paper` (the seed paper's static target; for comparison, not part of "
                           "the verdict)")
             : std::string())
     << (report.options.estimator_source.empty()
             ? std::string()
             : ". On the scenarios with a `measurement`, the controller runs the estimator of `" +
                   report.options.estimator_source + "`")
     << ". Verdict: **" << (report.all_passed ? "PASS" : "FAIL") << "**. Wall time "
     << Fmt(report.wall_time_s, 3) << " s on " << report.threads << " thread(s).\n\n";
  if (!report.baseline_failure.empty()) {
    md << "**Baseline failed**: " << report.baseline_failure << " (no baseline runs).\n\n";
  }
  md << "| scenario | controller | status | RMSE α_v [rad] | RMSE α_h [rad] | after transient α_v | "
        "after transient α_h | max abs error after transient α_v / α_h | effort τ_m / τ_t [N²m²s] | on bound τ_m / τ_t "
        "| rescales | saturations | singular F | CARE fallbacks | step median / p99 [µs] | verdict |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& sv : report.scenarios) {
    for (const ControllerValidation* cv : {&sv.tested, &sv.full_state, &sv.paper, &sv.baseline}) {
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
    for (const ControllerValidation* cv : {&sv.tested, &sv.paper, &sv.baseline}) {
      if (cv->run.controller.empty() || !cv->run.has_estimate) continue;
      md << "Estimator of `" << cv->run.controller
         << "`: RMSE of x̂ vs the plant's state after the transient (`estimation_rmse`):";
      for (int i = 0; i < kNx; ++i) {
        md << (i ? "," : "") << " " << StateName(i) << " " << Fmt(cv->run.estimation_rmse(i)) << " "
           << StateUnit(i);
      }
      md << ".\n\n";
    }
    if (!sv.full_state.run.controller.empty()) {
      md << "`" << kFullStateControllerName
         << "`: the same controller without its estimator, on the plant's full state (what the "
            "estimator costs; not part of the verdict).\n\n";
    }
    std::vector<std::pair<std::string, const ClosedLoopResult*>> traces;
    for (const ControllerValidation* cv : {&sv.tested, &sv.full_state, &sv.paper, &sv.baseline}) {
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
        const InputKind kind = traces.front().second->input;
        const char* in = InputName(kind, ch);
        PlotPanel p;
        p.ylabel = std::string(in) + " [" + InputUnit(kind) + "]";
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
  if (recorded) {
    RecordedMarkdown(*recorded, md);
    const std::string rec = file("traces_" + recorded->scenario + "_recorded.csv");
    WriteTraces(rec, recorded->traces);
    written.push_back(rec);
    const ScenarioValidation* sim = nullptr;
    for (const auto& sv : report.scenarios) {
      if (sv.scenario.name == recorded->scenario) sim = &sv;
    }
    if (can_plot && sim) {
      const std::string sim_csv =
          file("traces_" + recorded->scenario + "_" + sim->tested.run.controller + ".csv");
      Figure fig;
      fig.title = recorded->scenario + ": recorded run vs simulated prediction";
      for (int ch = 0; ch < 2; ++ch) {
        const char* out = ch == 0 ? "alpha_v" : "alpha_h";
        PlotPanel p;
        p.ylabel = std::string(out) + " [rad]";
        p.lines.push_back({rec, 1, CsvColumn(rec, ch == 0 ? "w_alpha_v" : "w_alpha_h"),
                           "reference", "lines lw 2 dt 2 lc rgb 'black'", ""});
        p.lines.push_back({sim_csv, 1, CsvColumn(sim_csv, out),
                           "simulated (" + sim->tested.run.controller + ")", "lines", ""});
        p.lines.push_back({rec, 1, CsvColumn(rec, out), "recorded", "lines", ""});
        fig.panels.push_back(p);
      }
      const std::string png = file(recorded->scenario + "_recorded.png");
      RenderFigure(fig, png);
      written.push_back(png);
      md << "![" << recorded->scenario << " recorded](" << Rel(png) << ")\n\n";
    }
  }
  if (plots && !can_plot) md << "(gnuplot not found: no plots were made)\n";
  const std::string json_path = file("report.json");
  nlohmann::json report_json = ValidationReportToJson(report);
  if (recorded) report_json["recorded"] = RecordedValidationToJson(*recorded);
  WriteFileAtomically(json_path, report_json.dump(2) + "\n");
  written.push_back(json_path);
  const std::string md_path = file("report.md");
  WriteFileAtomically(md_path, md.str());
  written.push_back(md_path);
  return written;
}

}  // namespace trms
