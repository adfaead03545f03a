// trms validate: closed-loop tracking validation with metrics, a side-by-side
// baseline, plots, a Monte-Carlo over identified uncertainty and a verdict.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include "cli_util.h"
#include "commands.h"
#include "stages.h"
#include "trms/errors.h"
#include "trms/lqr_hover.h"
#include "trms/mat_log.h"
#include "trms/recorded_validation.h"
#include "trms/output_policy.h"
#include "trms/tracking_validation.h"
#include "trms/tuning.h"
#include "trms/validation_report.h"

namespace trms::app {

int RunValidate(const ValidateArgs& a, std::ostream& out, ValidationReport* result_out) {
  const Parameters model = LoadParameters(a.model);
  const ControllerConfig config = LoadControllerConfig(a.controller);
  {
    // The file's `tuning:` section is checked as trms tune checks it.
    TuningBounds bounds;
    LoadTuningBounds(a.controller, &bounds);
    bounds.Resolve(config);
    std::string why;
    if (!bounds.IsValid(&why)) throw InputError(a.controller + ": tuning: " + why);
  }
  std::vector<Scenario> scenarios;
  for (const auto& s : a.scenarios) scenarios.push_back(LoadScenario(s));
  for (size_t i = 0; i < scenarios.size(); ++i) {
    for (size_t k = 0; k < i; ++k) {
      if (scenarios[i].name == scenarios[k].name) {
        throw InputError(scenarios[i].source + ": scenario name '" + scenarios[i].name +
                         "' is also the name of " + scenarios[k].source);
      }
    }
  }
  // --recorded: a log of the controller on the rig, compared with the
  // simulated prediction of its (one) scenario; checked before any closed loop.
  std::optional<Log> recorded_log;
  if (!a.map.empty() && a.recorded.empty()) throw InputError("--map: only with --recorded FILE.mat");
  if (!a.recorded.empty()) {
    if (scenarios.size() != 1) {
      throw InputError("--recorded: a recorded run is a run of one scenario; give exactly one "
                       "--scenario (got " + std::to_string(scenarios.size()) + ")");
    }
    recorded_log = ReadAnyLog(a.recorded, a.map.empty() ? MatColumnMap() : ParseMatColumnMap(a.map));
    CheckLogInput(*recorded_log, model, a.model);
    TracesFromLog(scenarios[0], *recorded_log);  // throws on a log that cannot be that run
    if (recorded_log->origin.format == "mat") Print(out, "%s\n", DescribeLogOrigin(*recorded_log).c_str());
  }
  ValidationOptions opt;
  if (!a.plant.empty()) {
    opt.plant = LoadParameters(a.plant);
    opt.plant_source = a.plant;
    CheckSameInput(model, a.model, *opt.plant, a.plant);
  }
  for (const Scenario& s : scenarios) {
    if (s.plant) CheckSameInput(model, a.model, *s.plant, s.plant_path);
  }
  if (!a.baseline.empty()) {
    opt.baseline = LoadControllerConfig(a.baseline);
    opt.baseline_source = a.baseline;
  }
  if (!a.estimator.empty()) {
    const ControllerConfig with = LoadControllerConfig(a.estimator);
    if (!with.estimator.enabled()) {
      throw InputError(a.estimator + ": --estimator: the file has no `estimator` (or `type: none`)");
    }
    opt.estimator = with.estimator;
    opt.estimator_source = a.estimator;
  }
  opt.monte_carlo = CheckCount("--monte-carlo", a.monte_carlo, kMaxMonteCarlo);
  if (!a.report_from.empty()) {
    opt.distribution = LoadPlantDistribution(a.report_from);
    CheckSameInput(model, a.model, opt.distribution->estimate, a.report_from);
  }
  opt.seed = a.seed;
  opt.threads = ClampThreads("--threads", a.threads);
  if (a.accurate) opt.closed_loop.simulator = ClosedLoopOptions::HighAccuracySimulatorOptions();
  for (const Scenario& s : scenarios) {
    CheckScenarioSteps(s, config.delta, a.controller);
    if (opt.baseline) CheckScenarioSteps(s, opt.baseline->delta, a.baseline);
  }
  std::string why;
  if (!opt.IsValid(&why)) throw InputError(why);
  // The controller under test is built once here so that its errors name its
  // file; an LQR whose CARE has no stabilising solution is a failed verdict.
  try {
    MakeController(config, model);
  } catch (const LqrHoverNoCareSolution& e) {
    std::fprintf(stderr, "trms validate: %s: %s: verdict FAIL (nothing written)\n",
                 a.controller.c_str(), e.what());
    return kExitFailed;
  } catch (const InputError& e) {
    throw InputError(a.controller + ": " + e.what());
  }
  // The output folder: checked, locked and staged before any closed loop.
  OutputPlan plan;
  plan.Input("--model", a.model);
  plan.Input("--controller", a.controller);
  plan.Input("--plant", a.plant);
  plan.Input("--baseline", a.baseline);
  plan.Input("--estimator", a.estimator);
  plan.Input("--report-from", a.report_from);
  plan.Input("--recorded", a.recorded);
  if (!a.map.empty() && a.map.find('=') == std::string::npos) plan.Input("--map", a.map);
  for (const Scenario& s : scenarios) AddScenarioInputs(s, &plan);
  plan.WholeFolder("--out", a.out);
  plan.Check();
  OutputFolder folder("--out", a.out, "validate", "report.json");
  const bool tty = isatty(fileno(stderr)) != 0;
  const ValidationReport report = RunValidation(
      model, config, scenarios, opt, [&](int done, int total) {
        if (a.quiet) return;
        if (tty) {
          std::fprintf(stderr, "\rtrms validate: %d/%d closed-loop runs", done, total);
          if (done == total) std::fprintf(stderr, "\n");
        } else if (done == total || (10 * done) / total != (10 * (done - 1)) / total) {
          // A log file gets a line per 10 %, not one per run.
          std::fprintf(stderr, "trms validate: %d/%d closed-loop runs\n", done, total);
        }
      });
  ValidationReport named = report;
  named.model_source = a.model;
  named.controller_source = a.controller;
  std::optional<RecordedValidation> recorded;
  if (recorded_log) {
    recorded = ValidateRecorded(scenarios[0], config, *recorded_log, report.scenarios[0].tested.run);
    // The verdict needs the recorded run to hold the scenario's thresholds too.
    named.all_passed = named.all_passed && recorded->passed;
  }
  if (result_out) *result_out = named;
  const auto files = WriteValidationOutputs(named, folder.staging(), !a.no_plots,
                                            recorded ? &*recorded : nullptr);
  folder.Commit();  // the new folder replaces the previous one as a whole
  Print(out, "trms validate: %s (%s) on %zu scenario(s), %.2f s wall\n", a.controller.c_str(),
        ControllerTypeName(config.type), scenarios.size(), report.wall_time_s);
  Print(out, "  %-14s %-10s %-9s %12s %12s %s\n", "scenario", "controller", "status",
        "rmse_at(α_v)", "rmse_at(α_h)", "verdict");
  for (const auto& sv : report.scenarios) {
    for (const ControllerValidation* cv : {&sv.tested, &sv.full_state, &sv.baseline}) {
      if (cv->run.controller.empty()) continue;
      const auto v = MetricValue(cv->run, "rmse_after_transient", "alpha_v");
      const auto h = MetricValue(cv->run, "rmse_after_transient", "alpha_h");
      const bool ok = cv->run.status == ClosedLoopStatus::kSuccess;
      // A failed run has no metrics: "-", never a made-up 0 or NaN.
      char vs[32] = "-", hs[32] = "-";
      if (ok && std::isfinite(*v)) std::snprintf(vs, sizeof vs, "%.5g", *v);
      if (ok && std::isfinite(*h)) std::snprintf(hs, sizeof hs, "%.5g", *h);
      Print(out, "  %-14s %-10s %-9s %12s %12s %s\n", sv.scenario.name.c_str(),
            cv->run.controller.c_str(), ok ? "ok" : ClosedLoopStatusName(cv->run.status),
            vs, hs,
            cv == &sv.baseline     ? "(baseline)"
            : cv == &sv.full_state ? "(full state)"
                                   : (cv->run.passed ? "pass" : "FAIL"));
      if (!cv->run.passed && cv != &sv.full_state) {
        for (const auto& f : cv->run.threshold_failures) Print(out, "      %s\n", f.c_str());
      }
    }
  }
  if (!report.baseline_failure.empty()) {
    Print(out, "  baseline failed: %s\n", report.baseline_failure.c_str());
  }
  if (recorded) {
    auto num = [](double v) {
      char b[32] = "-";
      if (std::isfinite(v)) std::snprintf(b, sizeof b, "%.5g", v);
      return std::string(b);
    };
    Print(out, "  recorded run %s (%zu rows): %s\n", a.recorded.c_str(), recorded->traces.size(),
          recorded->passed ? "pass" : "FAIL");
    for (const auto& f : recorded->run.threshold_failures) Print(out, "      %s\n", f.c_str());
    Print(out, "  %-30s %-8s %12s %12s %12s\n", "sim-to-real gap", "channel", "recorded",
          "simulated", "gap");
    for (const MetricGap& g : recorded->gaps) {
      if (g.metric != "rmse_after_transient" && g.metric != "max_abs_error_after_transient" &&
          g.metric != "effort_after_transient") {
        continue;
      }
      Print(out, "  %-30s %-8s %12s %12s %12s\n", g.metric.c_str(), g.channel.c_str(),
            num(g.recorded).c_str(), num(g.simulated).c_str(), num(g.gap).c_str());
    }
  }
  Print(out, "  report: %s/report.json, %s/report.md (%zu files)\n", a.out.c_str(), a.out.c_str(),
        files.size());
  Print(out, "  verdict: %s\n", named.all_passed ? "PASS" : "FAIL");
  return named.all_passed ? kExitOk : kExitFailed;
}

void RegisterValidate(CLI::App& app, CommandRegistry& registry) {
  auto a = std::make_shared<ValidateArgs>();
  CLI::App* sub = app.add_subcommand(
      "validate",
      "Validate tracking in closed loop against the hover-LQR baseline; metrics, plots, verdict "
      "(exit 0 all pass, 1 any fail, 2 error)");
  sub->add_option("--model", a->model, "Controller's model parameters (YAML)")->required();
  sub->add_option("--controller", a->controller, "Controller file (YAML)")->required();
  sub->add_option("--scenario", a->scenarios, "Scenario file (YAML); repeatable")->required();
  sub->add_option("--plant", a->plant,
                  "Plant parameters (YAML) for every scenario (default: the scenario's plant, "
                  "else the model)");
  sub->add_option("--baseline", a->baseline,
                  "Controller file whose delta, Q, R give the hover-LQR baseline (default: "
                  "--controller's; the input bounds are always --controller's)");
  sub->add_option("--estimator", a->estimator,
                  "Controller file whose `estimator:` block the controller runs on every scenario "
                  "with a `measurement` (e.g. data/controllers/encoders.yaml): a full-state "
                  "controller then sees only the measured channels, as on the rig; shown beside "
                  "its full-state run (rh_lqr_full_state)");
  sub->add_option("--monte-carlo", a->monte_carlo,
                  "Number of plants drawn from --report-from's estimate and covariance")
      ->capture_default_str();
  sub->add_option("--report-from", a->report_from, "Identification report (trms identify --report)");
  sub->add_option("--seed", a->seed, "Seed of the Monte-Carlo draws")->check(SeedValidator())
      ->capture_default_str();
  sub->add_option("--threads", a->threads, "Threads (0: all cores)")->capture_default_str();
  sub->add_option("--out", a->out, "Output folder")->required();
  sub->add_option("--recorded", a->recorded,
                  "Log (CSV or .mat) of the controller running the --scenario on the rig: its "
                  "metrics beside the simulated prediction, and the sim-to-real gap per metric "
                  "and channel (report.json `recorded`); the verdict needs it to pass too");
  sub->add_option("--map", a->map, kMapHelp);
  sub->add_flag("--no-plots", a->no_plots, "Skip the plots");
  sub->add_flag("--accurate", a->accurate,
                "High-accuracy plant integration: CVODE Adams at rtol 1e-10 (default: "
                "Dormand-Prince 5(4) at rtol 1e-7, ~10x faster)");
  sub->add_flag("--quiet", a->quiet, "No progress on stderr");
  registry.Add(sub, [a]() { return RunValidate(*a, std::cout); });
}

}  // namespace trms::app
