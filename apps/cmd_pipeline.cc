// trms pipeline: the whole mission on one command — identify the model from
// logs, tune the controller on the identified model, validate its tracking —
// and one summary.md linking every report and plot.
//
// The stages run in this process, through the same functions the subcommands
// identify, tune and validate run (stages.h), with the arguments a user would
// type for them (the command line is echoed for each stage): the same output
// files, the same stdout summary per stage (also in <out>/<stage>/stdout.txt)
// and the same exit codes. The summary is rendered from the stages' typed
// results.
#include <fnmatch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "cli_util.h"
#include "commands.h"
#include "stages.h"
#include "trms/errors.h"
#include "trms/io.h"
#include "trms/parallel.h"
#include "trms/parameters.h"
#include "trms/output_policy.h"

namespace trms::app {

namespace {

// The stages run with the staging folder's paths (output_policy.h): what they
// print and write names the folder the user asked for instead, which is where
// everything is once the staging folder is swapped in.
std::string Relocated(std::string text, const std::string& staging, const std::string& target) {
  for (size_t pos = text.find(staging); pos != std::string::npos;
       pos = text.find(staging, pos + target.size())) {
    text.replace(pos, staging.size(), target);
  }
  return text;
}

// Relocated() on every text output of the staging folder (JSON, Markdown,
// YAML, CSV, logs); plots are left alone.
void RelocateStagedPaths(const std::string& staging, const std::string& target) {
  namespace fs = std::filesystem;
  for (const auto& entry : fs::recursive_directory_iterator(staging)) {
    if (!entry.is_regular_file()) continue;
    const std::string ext = entry.path().extension().string();
    if (ext != ".json" && ext != ".md" && ext != ".yaml" && ext != ".csv" && ext != ".txt") continue;
    const std::string path = entry.path().string();
    const std::string text = ReadFile(path);
    const std::string moved = Relocated(text, staging, target);
    if (moved != text) WriteFileAtomically(path, moved);
  }
}

namespace fs = std::filesystem;

struct PipelineArgs {
  std::string logs = "data/logs", params = "data/params/table1.yaml",
              controller = "data/controllers/default.yaml", scenarios = "data/scenarios", out;
  std::string estimator;  // controller file whose `estimator` runs on measured scenarios
  std::string train_glob = "train_*.csv", validate_glob = "validate_*.csv";
  // Tuned on five of the six shipped scenarios; fast_reference stays unseen,
  // the check that the tuning generalises. Tuning on fig4+fig5 alone gave a
  // controller that diverged on the noise, rest-start and faster-reference
  // scenarios (measured; docs/tune.md).
  std::string tune_on = "fig4,fig5,noise,rest_start,mismatch15";
  int64_t budget = 1000;  // candidates over the 5 tuning scenarios (timing: README)
  int monte_carlo = 20, threads = 0;
  uint64_t seed = 1;
  bool no_plots = false;
};

// Shell quoting, for the echoed command lines (copy-pasteable).
std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

std::vector<std::string> Glob(const std::string& dir, const std::string& pattern) {
  std::vector<std::string> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir + ": not a folder");
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    if (fnmatch(pattern.c_str(), e.path().filename().c_str(), 0) == 0) out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

struct StageResult {
  int exit_code = 0;
  double seconds = 0;
};

// Runs one stage: echoes its command line, writes its stdout summary to `log`
// and to stderr, and turns an error into the subcommand's "trms: error: ..."
// line and exit code 2.
// `paths` maps the staging folder onto the target in what the stage prints.
StageResult RunStage(const std::string& name, const std::string& command, const std::string& log,
                     const std::function<int(std::ostream&)>& stage,
                     const std::function<std::string(const std::string&)>& paths) {
  std::fprintf(stderr, "== trms pipeline: %s\n   %s\n", name.c_str(), paths(command).c_str());
  const auto t0 = std::chrono::steady_clock::now();
  std::ostringstream out;
  StageResult r;
  std::string error;
  try {
    r.exit_code = stage(out);
  } catch (const std::exception& e) {
    error = ErrorMessage(e);
    r.exit_code = kExitError;
  }
  WriteFileAtomically(log, out.str());
  std::fputs(paths(out.str()).c_str(), stderr);
  if (!error.empty()) std::fprintf(stderr, "trms: error: %s\n", paths(error).c_str());
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::string Num(double v, int prec = 4) {
  if (!std::isfinite(v)) return "n/a";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", prec, v);
  return buf;
}

// The run of the controller named `name` in a scenario, as report.json keys it
// (the baseline's entry wins when both have the same name), or null.
const ControllerValidation* FindRun(const ScenarioValidation& sv, const std::string& name) {
  if (sv.baseline.run.controller == name) return &sv.baseline;
  if (sv.tested.run.controller == name) return &sv.tested;
  if (sv.full_state.run.controller == name) return &sv.full_state;
  return nullptr;
}

int RunPipeline(const PipelineArgs& a) {
  const int nthreads = ClampThreads("--threads", a.threads);
  CheckCount("--monte-carlo", a.monte_carlo, kMaxMonteCarlo);
  const std::vector<std::string> train = Glob(a.logs, a.train_glob);
  const std::vector<std::string> held_out = Glob(a.logs, a.validate_glob);
  if (train.empty()) {
    throw InputError(a.logs + ": no training log matches '" + a.train_glob + "' (--train-glob)");
  }
  std::vector<std::string> scenario_files = Glob(a.scenarios, "*.yaml");
  if (scenario_files.empty()) throw InputError(a.scenarios + ": no scenario file (*.yaml)");
  std::vector<std::string> tune_files;
  {
    std::stringstream ss(a.tune_on);
    std::string name;
    while (std::getline(ss, name, ',')) {
      const std::string f = (fs::path(a.scenarios) / (name + ".yaml")).string();
      if (!fs::exists(f)) throw InputError("--tune-on: no scenario file " + f);
      tune_files.push_back(f);
    }
  }
  // The output folder as a whole (output_policy.h): locked, written into a
  // fresh sibling and swapped in only when the run completes, so a failed or
  // interrupted run leaves the previous folder intact.
  OutputPlan plan;
  plan.Input("--params", a.params);
  plan.Input("--controller", a.controller);
  plan.Input("--logs", a.logs);
  plan.Input("--scenarios", a.scenarios);
  plan.Input("--estimator", a.estimator);
  plan.WholeFolder("--out", a.out);
  plan.Check();
  OutputFolder folder("--out", a.out, "pipeline", "summary.md");
  const std::string out = folder.staging();
  const auto paths = [&](const std::string& text) { return Relocated(text, out, folder.target()); };
  const std::string threads = " --threads " + std::to_string(nthreads);
  MakeDirectories(out + "/identify");
  MakeDirectories(out + "/tune");

  // 1. identify
  IdentifyArgs ia;
  ia.params = a.params;
  ia.logs = train;
  ia.validate = held_out;
  ia.threads = nthreads;
  ia.out = out + "/identify/fit.yaml";
  ia.report = out + "/identify/report.json";
  if (!a.no_plots) ia.plots = out + "/identify/plots";
  std::string cmd = "trms identify --params " + Quote(ia.params);
  for (const auto& l : ia.logs) cmd += " --log " + Quote(l);
  for (const auto& l : ia.validate) cmd += " --validate " + Quote(l);
  cmd += threads + " --out " + Quote(ia.out) + " --report " + Quote(ia.report) +
         (ia.plots.empty() ? "" : " --plots " + Quote(ia.plots));
  IdentifyResult idr;
  const StageResult id = RunStage("identify", cmd, out + "/identify/stdout.txt",
                                  [&](std::ostream& o) { return RunIdentify(ia, o, &idr); }, paths);
  if (id.exit_code != 0) {
    std::fprintf(stderr, "trms pipeline: identification failed (exit %d): stopping\n", id.exit_code);
    return id.exit_code == 1 ? kExitFailed : kExitError;
  }
  // 2. tune on the identified model
  TuneArgs ta;
  ta.model = ia.out;
  ta.controller = a.controller;
  ta.scenarios = tune_files;
  ta.budget = a.budget;
  ta.seed = a.seed;
  ta.threads = nthreads;
  // Robust by default, but no perturbed plants here: the five tuning
  // scenarios already hold a 15 % plant (mismatch15), noise and a start from
  // rest, and K corners would triple the tune's time (README's main job); the
  // robustness check still guards every tuning scenario.
  ta.robust = 0;
  ta.out = out + "/tune/tuned.yaml";
  ta.report = out + "/tune/report.json";
  if (!a.no_plots) ta.plots = out + "/tune";
  cmd = "trms tune --model " + Quote(ta.model) + " --controller " + Quote(ta.controller);
  for (const auto& s : ta.scenarios) cmd += " --scenario " + Quote(s);
  cmd += " --budget " + std::to_string(ta.budget) + " --robust 0 --seed " + std::to_string(ta.seed) + threads +
         " --out " + Quote(ta.out) + " --report " + Quote(ta.report) +
         (ta.plots.empty() ? "" : " --plots " + Quote(ta.plots));
  TuningResult tur;
  const StageResult tu = RunStage("tune", cmd, out + "/tune/stdout.txt",
                                  [&](std::ostream& o) { return RunTune(ta, o, &tur); }, paths);
  if (tu.exit_code != 0) {
    std::fprintf(stderr, "trms pipeline: tuning failed (exit %d): stopping\n", tu.exit_code);
    return kExitError;
  }
  // 3. validate on the identified model and over its uncertainty
  ValidateArgs va_args;
  va_args.model = ia.out;
  va_args.controller = ta.out;
  va_args.baseline = a.controller;
  va_args.estimator = a.estimator;
  va_args.scenarios = scenario_files;
  if (a.monte_carlo > 0) {
    va_args.monte_carlo = a.monte_carlo;
    va_args.report_from = ia.report;
  }
  va_args.seed = a.seed;
  va_args.threads = nthreads;
  va_args.out = out + "/validate";
  va_args.no_plots = a.no_plots;
  cmd = "trms validate --model " + Quote(va_args.model) + " --controller " +
        Quote(va_args.controller) + " --baseline " + Quote(va_args.baseline) +
        (a.estimator.empty() ? "" : " --estimator " + Quote(a.estimator));
  for (const auto& s : va_args.scenarios) cmd += " --scenario " + Quote(s);
  if (va_args.monte_carlo > 0) {
    cmd += " --monte-carlo " + std::to_string(va_args.monte_carlo) + " --report-from " +
           Quote(va_args.report_from);
  }
  cmd += " --seed " + std::to_string(va_args.seed) + threads + " --out " + Quote(va_args.out) +
         (a.no_plots ? " --no-plots" : "");
  // The validate stage swaps its own --out folder in: its log is moved into it after.
  ValidationReport var;
  const StageResult va = RunStage("validate", cmd, out + "/.validate_stdout.txt",
                                  [&](std::ostream& o) { return RunValidate(va_args, o, &var); }, paths);
  {
    std::error_code ec;
    fs::rename(out + "/.validate_stdout.txt", out + "/validate/stdout.txt", ec);
  }
  if (va.exit_code == kExitError) {
    std::fprintf(stderr, "trms pipeline: validation could not run (exit 2)\n");
    return kExitError;
  }

  // Summary, from the stages' results.
  std::ostringstream md, screen;
  md << "# trms pipeline\n\nidentify → tune → validate on `" << a.logs << "` (training: ";
  for (const auto& l : train) md << "`" << fs::path(l).filename().string() << "` ";
  md << "; held out: ";
  for (const auto& l : held_out) md << "`" << fs::path(l).filename().string() << "` ";
  md << ").\n\n| stage | wall time [s] | exit | outputs |\n|---|---|---|---|\n";
  md << "| identify | " << Num(id.seconds, 3) << " | " << id.exit_code
     << " | [fit.yaml](identify/fit.yaml), [report.json](identify/report.json), "
     << (a.no_plots ? "" : "[plots](identify/plots/)") << " |\n";
  md << "| tune | " << Num(tu.seconds, 3) << " | " << tu.exit_code
     << " | [tuned.yaml](tune/tuned.yaml), [report.json](tune/report.json)"
     << (a.no_plots ? "" : ", [convergence](tune/convergence.png)") << " |\n";
  md << "| validate | " << Num(va.seconds, 3) << " | " << va.exit_code
     << " | [report.md](validate/report.md), [report.json](validate/report.json) |\n\n";

  const FitResult& fit = idr.fit;
  screen << "trms pipeline: " << folder.target() << "\n";
  screen << "  identify  " << Num(id.seconds, 3) << " s: " << fit.solver.iterations
         << " iterations, " << fit.solver.termination << ", " << fit.unidentifiable.size()
         << " unidentifiable\n";
  md << "## Identification\n\n";
  // Free-run scores by log and channel, in name order (as report.json lists them).
  std::map<std::string, std::map<std::string, const ChannelScore*>> scores;
  for (const LogValidation& v : idr.validation) {
    auto& row = scores[v.name];
    for (const ChannelScore& s : v.scores) row[StateName(s.channel)] = &s;
  }
  md << "| log | channel | fit % | RMSE |\n|---|---|---|---|\n";
  for (const auto& [log, chans] : scores) {
    std::string line;
    for (const auto& [ch, s] : chans) {
      md << "| " << log << " | " << ch << " | " << Num(s->fit_percent) << " | " << Num(s->rmse)
         << " |\n";
      line += " " + ch + " " + Num(s->fit_percent, 3) + "%";
    }
    screen << "    fit " << log << ":" << line << "\n";
  }
  if (!fit.unidentifiable.empty()) {
    md << "\nNot determined by the data (flagged, not trusted): [";
    for (size_t k = 0; k < fit.unidentifiable.size(); ++k) {
      md << (k ? "," : "") << '"' << ParameterTable()[fit.unidentifiable[k]].name << '"';
    }
    md << "]\n";
  }
  md << "\n## Tuning\n\nObjective " << Num(tur.start_cost) << " → " << Num(tur.best_cost) << " ("
     << Num(tur.improvement_percent, 3) << " % better) in " << tur.evaluations << " evaluations, "
     << Num(tur.wall_seconds, 3) << " s.\n\n";
  if (!a.no_plots) md << "![convergence](tune/convergence.png)\n\n";
  screen << "  tune      " << Num(tu.seconds, 3) << " s: objective " << Num(tur.start_cost)
         << " -> " << Num(tur.best_cost) << " (" << Num(tur.improvement_percent, 3) << " %)\n";
  md << "## Validation\n\nVerdict: **" << (var.all_passed ? "PASS" : "FAIL")
     << "** — details in [validate/report.md](validate/report.md).\n\n";
  md << "| scenario | in tuning | RMSE after transient α_v [rad] (adaptive / baseline) | α_h "
        "(adaptive / baseline) | Monte-Carlo p95 α_v / α_h (adaptive) | verdict |\n"
        "|---|---|---|---|---|---|\n";
  screen << "  validate  " << Num(va.seconds, 3) << " s: " << (var.all_passed ? "PASS" : "FAIL")
         << "\n";
  std::set<std::string> tuned_on;
  for (const auto& f : tune_files) tuned_on.insert(fs::path(f).stem().string());
  std::map<std::string, const ScenarioValidation*> by_name;
  for (const ScenarioValidation& sv : var.scenarios) by_name[sv.scenario.name] = &sv;
  for (const auto& [name, sv] : by_name) {
    // A failed run has no metrics: show its status instead of a number.
    auto rmse = [&, sv = sv](const char* c, const char* ch) -> std::string {
      const ControllerValidation* cv = FindRun(*sv, c);
      if (!cv) return "n/a";
      if (cv->run.status != ClosedLoopStatus::kSuccess) return ClosedLoopStatusName(cv->run.status);
      return Num(*MetricValue(cv->run, "rmse_after_transient", ch));
    };
    auto p95 = [&, sv = sv](const char* ch) -> std::string {
      const ControllerValidation* cv = FindRun(*sv, "rh_lqr");
      if (!cv || !cv->monte_carlo) return "—";
      const auto it = cv->monte_carlo->metrics.find("rmse_after_transient");
      if (it == cv->monte_carlo->metrics.end()) return "—";
      const auto jt = it->second.find(ch);
      return jt == it->second.end() ? "n/a" : Num(jt->second.p95);
    };
    const bool seen = tuned_on.count(name) > 0;
    md << "| " << name << " | " << (seen ? "yes" : "**no (unseen)**") << " | "
       << rmse("rh_lqr", "alpha_v") << " / " << rmse("lqr_hover", "alpha_v") << " | "
       << rmse("rh_lqr", "alpha_h") << " / " << rmse("lqr_hover", "alpha_h") << " | "
       << p95("alpha_v") << " / " << p95("alpha_h") << " | "
       << (sv->passed ? "pass" : "**fail**") << " |\n";
    char line[240];
    std::snprintf(line, sizeof line,
                  "    %-15s %-7s rmse_at alpha_v %-9s (baseline %-9s) alpha_h %-9s (baseline %-9s) %s\n",
                  name.c_str(), seen ? "tuned" : "unseen", rmse("rh_lqr", "alpha_v").c_str(),
                  rmse("lqr_hover", "alpha_v").c_str(), rmse("rh_lqr", "alpha_h").c_str(),
                  rmse("lqr_hover", "alpha_h").c_str(), sv->passed ? "pass" : "FAIL");
    screen << line;
  }
  // Scenarios that measure only some channels: with which state the tuned
  // controller ran there, and what the estimator costs against the full state.
  for (const auto& [name, sv] : by_name) {
    if (!sv->scenario.measurement.enabled) continue;
    const ControllerValidation* fs_run = FindRun(*sv, "rh_lqr_full_state");
    if (fs_run && fs_run->run.status == ClosedLoopStatus::kSuccess) {
      const std::string fv = Num(*MetricValue(fs_run->run, "rmse_after_transient", "alpha_v"));
      const std::string fh = Num(*MetricValue(fs_run->run, "rmse_after_transient", "alpha_h"));
      md << "\n`" << name << "` measures only some channels: the tuned controller ran the estimator of `"
         << a.estimator << "` (--estimator); the same controller on the full state: " << fv << " / "
         << fh << " rad.\n";
      screen << "    " << name << ": with the estimator of " << a.estimator << "; full state " << fv
             << " / " << fh << "\n";
    } else if (fs_run) {
      md << "\n`" << name << "`: the tuned controller ran the estimator of `" << a.estimator
         << "`; its full-state run: " << ClosedLoopStatusName(fs_run->run.status) << ".\n";
    } else {
      md << "\n`" << name << "` measures only some channels, but the tuned controller has no "
            "estimator and ran on the full state (its row equals a full-state run): give "
            "`--estimator` (e.g. data/controllers/encoders.yaml).\n";
    }
  }
  for (const auto& [name, sv] : by_name) {
    if (!a.no_plots) md << "\n![" << name << "](validate/" << name << "_tracking.png)\n";
  }
  md << "\n";
  WriteFileAtomically(out + "/summary.md", md.str());
  RelocateStagedPaths(out, folder.target());
  folder.Commit();
  screen << "  summary: " << folder.target() << "/summary.md\n";
  std::fputs(screen.str().c_str(), stdout);
  return va.exit_code == 0 ? kExitOk : kExitFailed;
}
}  // namespace

void RegisterPipeline(CLI::App& app, CommandRegistry& registry) {
  auto a = std::make_shared<PipelineArgs>();
  CLI::App* sub = app.add_subcommand(
      "pipeline", "identify -> tune -> validate on logs, with one summary.md (the README's main job)");
  sub->add_option("--logs", a->logs, "Folder of logs")->capture_default_str();
  sub->add_option("--train-glob", a->train_glob, "Training logs in --logs")->capture_default_str();
  sub->add_option("--validate-glob", a->validate_glob, "Held-out logs in --logs")
      ->capture_default_str();
  sub->add_option("--params", a->params, "Initial parameters for the fit")->capture_default_str();
  sub->add_option("--controller", a->controller, "Start controller for the tuning")
      ->capture_default_str();
  sub->add_option("--scenarios", a->scenarios, "Folder of scenarios (all are validated)")
      ->capture_default_str();
  sub->add_option("--tune-on", a->tune_on, "Scenario names (in --scenarios) to tune on")
      ->capture_default_str();
  sub->add_option("--estimator", a->estimator,
                  "Controller file whose `estimator:` block the tuned controller runs on the "
                  "scenarios with a `measurement` (e.g. data/controllers/encoders.yaml; default: "
                  "none, those scenarios see the full state)");
  sub->add_option("--budget", a->budget, "Tuning budget (evaluations)")->capture_default_str();
  sub->add_option("--monte-carlo", a->monte_carlo,
                  "Plants drawn from the fit's uncertainty in the validation (0: none)")
      ->capture_default_str();
  sub->add_option("--seed", a->seed, "Seed (tuning, Monte-Carlo)")->check(SeedValidator())
      ->capture_default_str();
  sub->add_option("--threads", a->threads, "Threads (0: all cores)")->capture_default_str();
  sub->add_option("--out", a->out, "Output folder")->required();
  sub->add_flag("--no-plots", a->no_plots, "Skip the plots");
  registry.Add(sub, [a]() { return RunPipeline(*a); });
}

}  // namespace trms::app
