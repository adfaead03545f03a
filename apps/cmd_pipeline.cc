// trms pipeline: the whole mission on one command — identify the model from
// logs, tune the controller on the identified model, validate its tracking —
// and one summary.md linking every report and plot.
//
// Each stage runs this same executable's subcommand as a child process
// (identify, tune, validate), so the pipeline does exactly what a user typing
// the three commands would, with the same outputs and exit codes.
#include <fnmatch.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "cli_util.h"
#include "commands.h"
#include "trms/errors.h"
#include "trms/io.h"
#include "trms/output_policy.h"

namespace trms::app {

namespace {
namespace fs = std::filesystem;

struct PipelineArgs {
  std::string logs = "data/logs", params = "data/params/table1.yaml",
              controller = "data/controllers/default.yaml", scenarios = "data/scenarios", out;
  std::string train_glob = "train_*.csv", validate_glob = "validate_*.csv";
  // Tuned on five of the six shipped scenarios; fast_reference stays unseen,
  // the check that the tuning generalises. Tuning on fig4+fig5 alone gave a
  // controller that diverged on the noise, rest-start and faster-reference
  // scenarios (measured; docs/tune.md).
  std::string tune_on = "fig4,fig5,noise,rest_start,mismatch15";
  int64_t budget = 250;  // ~80 s on 2 cores (0.3 s per candidate over 5 scenarios)
  int monte_carlo = 20, threads = 0;
  uint64_t seed = 1;
  bool no_plots = false;
};

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

std::string SelfExe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw InputError("pipeline: cannot find the trms executable (/proc/self/exe)");
  return p.string();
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

StageResult RunStage(const std::string& name, const std::string& command, const std::string& log) {
  std::fprintf(stderr, "== trms pipeline: %s\n   %s\n", name.c_str(), command.c_str());
  const auto t0 = std::chrono::steady_clock::now();
  // The stage's stdout goes to its log and to our stderr; its progress
  // (stderr) passes through.
  const std::string cmd = command + " | tee " + Quote(log) + " 1>&2; exit ${PIPESTATUS[0]}";
  const std::string full = "bash -c " + Quote("set -o pipefail; " + cmd);
  const int status = std::system(full.c_str());
  StageResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 2;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

nlohmann::json ReadJson(const std::string& path) {
  try {
    return nlohmann::json::parse(ReadFile(path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": " + e.what());
  }
}

std::string Num(const nlohmann::json& j, int prec = 4) {
  if (!j.is_number()) return "n/a";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", prec, j.get<double>());
  return buf;
}

int RunPipeline(const PipelineArgs& a) {
  const std::string self = SelfExe();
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
  plan.WholeFolder("--out", a.out);
  plan.Check();
  OutputFolder folder("--out", a.out, "pipeline", "summary.md");
  const std::string out = folder.staging();
  const std::string threads = " --threads " + std::to_string(nthreads);
  const std::string plots = a.no_plots ? "" : " --plots " + Quote(out + "/identify/plots");
  MakeDirectories(out + "/identify");
  MakeDirectories(out + "/tune");

  // 1. identify
  std::string cmd = Quote(self) + " identify --params " + Quote(a.params);
  for (const auto& l : train) cmd += " --log " + Quote(l);
  for (const auto& l : held_out) cmd += " --validate " + Quote(l);
  cmd += threads + " --out " + Quote(out + "/identify/fit.yaml") + " --report " +
         Quote(out + "/identify/report.json") + plots;
  const StageResult id = RunStage("identify", cmd, out + "/identify/stdout.txt");
  if (id.exit_code != 0) {
    std::fprintf(stderr, "trms pipeline: identification failed (exit %d): stopping\n", id.exit_code);
    return id.exit_code == 1 ? kExitFailed : kExitError;
  }
  // 2. tune on the identified model
  cmd = Quote(self) + " tune --model " + Quote(out + "/identify/fit.yaml") + " --controller " +
        Quote(a.controller);
  for (const auto& s : tune_files) cmd += " --scenario " + Quote(s);
  cmd += " --budget " + std::to_string(a.budget) + " --seed " + std::to_string(a.seed) + threads +
         " --out " + Quote(out + "/tune/tuned.yaml") + " --report " +
         Quote(out + "/tune/report.json") + (a.no_plots ? "" : " --plots " + Quote(out + "/tune"));
  const StageResult tu = RunStage("tune", cmd, out + "/tune/stdout.txt");
  if (tu.exit_code != 0) {
    std::fprintf(stderr, "trms pipeline: tuning failed (exit %d): stopping\n", tu.exit_code);
    return kExitError;
  }
  // 3. validate on the identified model and over its uncertainty
  cmd = Quote(self) + " validate --model " + Quote(out + "/identify/fit.yaml") + " --controller " +
        Quote(out + "/tune/tuned.yaml") + " --baseline " + Quote(a.controller);
  for (const auto& s : scenario_files) cmd += " --scenario " + Quote(s);
  if (a.monte_carlo > 0) {
    cmd += " --monte-carlo " + std::to_string(a.monte_carlo) + " --report-from " +
           Quote(out + "/identify/report.json");
  }
  cmd += " --seed " + std::to_string(a.seed) + threads + " --out " + Quote(out + "/validate") +
         (a.no_plots ? " --no-plots" : "");
  // The validate stage swaps its own --out folder in: its log is moved into it after.
  const StageResult va = RunStage("validate", cmd, out + "/.validate_stdout.txt");
  {
    std::error_code ec;
    fs::rename(out + "/.validate_stdout.txt", out + "/validate/stdout.txt", ec);
  }
  if (va.exit_code == kExitError) {
    std::fprintf(stderr, "trms pipeline: validation could not run (exit 2)\n");
    return kExitError;
  }

  // Summary.
  const nlohmann::json idr = ReadJson(out + "/identify/report.json");
  const nlohmann::json tur = ReadJson(out + "/tune/report.json");
  const nlohmann::json var = ReadJson(out + "/validate/report.json");
  std::ostringstream md, screen;
  md << "# trms pipeline\n\nidentify → tune → validate on `" << a.logs << "` (training: ";
  for (const auto& l : train) md << "`" << fs::path(l).filename().string() << "` ";
  md << "; held out: ";
  for (const auto& l : held_out) md << "`" << fs::path(l).filename().string() << "` ";
  md << ").\n\n| stage | wall time [s] | exit | outputs |\n|---|---|---|---|\n";
  md << "| identify | " << Num(nlohmann::json(id.seconds), 3) << " | " << id.exit_code
     << " | [fit.yaml](identify/fit.yaml), [report.json](identify/report.json), "
     << (a.no_plots ? "" : "[plots](identify/plots/)") << " |\n";
  md << "| tune | " << Num(nlohmann::json(tu.seconds), 3) << " | " << tu.exit_code
     << " | [tuned.yaml](tune/tuned.yaml), [report.json](tune/report.json)"
     << (a.no_plots ? "" : ", [convergence](tune/convergence.png)") << " |\n";
  md << "| validate | " << Num(nlohmann::json(va.seconds), 3) << " | " << va.exit_code
     << " | [report.md](validate/report.md), [report.json](validate/report.json) |\n\n";

  screen << "trms pipeline: " << folder.target() << "\n";
  screen << "  identify  " << Num(nlohmann::json(id.seconds), 3) << " s: ";
  if (idr.contains("solver")) {
    screen << idr["solver"].value("iterations", 0) << " iterations, "
           << idr["solver"].value("termination", std::string("?"));
  }
  if (idr.contains("unidentifiable")) screen << ", " << idr["unidentifiable"].size() << " unidentifiable";
  screen << "\n";
  md << "## Identification\n\n";
  if (idr.contains("fit_percent")) {
    md << "| log | channel | fit % | RMSE |\n|---|---|---|---|\n";
    for (const auto& [log, chans] : idr["fit_percent"].items()) {
      std::string line;
      for (const auto& [ch, v] : chans.items()) {
        md << "| " << log << " | " << ch << " | " << Num(v) << " | "
           << Num(idr["rmse"][log][ch]) << " |\n";
        line += " " + ch + " " + Num(v, 3) + "%";
      }
      screen << "    fit " << log << ":" << line << "\n";
    }
  }
  if (idr.contains("unidentifiable") && !idr["unidentifiable"].empty()) {
    md << "\nNot determined by the data (flagged, not trusted): " << idr["unidentifiable"].dump()
       << "\n";
  }
  md << "\n## Tuning\n\nObjective " << Num(tur["start_cost"]) << " → " << Num(tur["best_cost"])
     << " (" << Num(tur["improvement_percent"], 3) << " % better) in " << tur["evaluations"]
     << " evaluations, " << Num(tur["wall_seconds"], 3) << " s.\n\n";
  if (!a.no_plots) md << "![convergence](tune/convergence.png)\n\n";
  screen << "  tune      " << Num(nlohmann::json(tu.seconds), 3) << " s: objective "
         << Num(tur["start_cost"]) << " -> " << Num(tur["best_cost"]) << " ("
         << Num(tur["improvement_percent"], 3) << " %)\n";
  md << "## Validation\n\nVerdict: **" << (var.value("all_passed", false) ? "PASS" : "FAIL")
     << "** — details in [validate/report.md](validate/report.md).\n\n";
  md << "| scenario | in tuning | RMSE after transient α_v [rad] (adaptive / baseline) | α_h "
        "(adaptive / baseline) | Monte-Carlo p95 α_v / α_h (adaptive) | verdict |\n"
        "|---|---|---|---|---|---|\n";
  screen << "  validate  " << Num(nlohmann::json(va.seconds), 3) << " s: "
         << (var.value("all_passed", false) ? "PASS" : "FAIL") << "\n";
  std::set<std::string> tuned_on;
  for (const auto& f : tune_files) tuned_on.insert(fs::path(f).stem().string());
  for (const auto& item : var["scenarios"].items()) {
    // (No structured binding: C++17 lambdas cannot capture one.)
    const std::string name = item.key();
    const nlohmann::json& s = item.value();
    // A failed run has no metrics: show its status instead of a number.
    auto rmse = [&](const char* c, const char* ch) -> std::string {
      if (!s.contains(c)) return "n/a";
      if (s[c].value("status", std::string()) != "success") return s[c].value("status", std::string("failed"));
      return Num(s[c]["rmse_after_transient"][ch]);
    };
    auto p95 = [&](const char* ch) -> std::string {
      const auto& mc = s["rh_lqr"]["monte_carlo"];
      if (!mc.is_object() || !mc["metrics"].contains("rmse_after_transient")) return "—";
      return Num(mc["metrics"]["rmse_after_transient"][ch]["p95"]);
    };
    const bool seen = tuned_on.count(name) > 0;
    md << "| " << name << " | " << (seen ? "yes" : "**no (unseen)**") << " | "
       << rmse("rh_lqr", "alpha_v") << " / " << rmse("lqr_hover", "alpha_v") << " | "
       << rmse("rh_lqr", "alpha_h") << " / " << rmse("lqr_hover", "alpha_h") << " | "
       << p95("alpha_v") << " / " << p95("alpha_h") << " | "
       << (s.value("passed", false) ? "pass" : "**fail**") << " |\n";
    char line[240];
    std::snprintf(line, sizeof line,
                  "    %-15s %-7s rmse_at alpha_v %-9s (baseline %-9s) alpha_h %-9s (baseline %-9s) %s\n",
                  name.c_str(), seen ? "tuned" : "unseen", rmse("rh_lqr", "alpha_v").c_str(),
                  rmse("lqr_hover", "alpha_v").c_str(), rmse("rh_lqr", "alpha_h").c_str(),
                  rmse("lqr_hover", "alpha_h").c_str(), s.value("passed", false) ? "pass" : "FAIL");
    screen << line;
  }
  for (const auto& [name, s] : var["scenarios"].items()) {
    if (!a.no_plots) md << "\n![" << name << "](validate/" << name << "_tracking.png)\n";
  }
  md << "\n";
  WriteFileAtomically(out + "/summary.md", md.str());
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
