// trms tune: auto-tune Q, R, mu, gamma of the adaptive RH-LQR by
// simulation-in-the-loop CMA-ES; threads on one machine, ranks over MPI.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli_util.h"
#include "commands.h"
#include "stages.h"
#include "trms/errors.h"
#include "trms/io.h"
#include "trms/output_policy.h"
#include "trms/tune_mpi.h"
#include "trms/tuning.h"
#include "trms/tuning_report.h"

namespace trms::app {

namespace {

void ParseBounds(const std::string& flag, const std::string& text, int n, double* out_log10) {
  if (text.empty()) return;
  const std::vector<double> v = ParseNumberList(flag, text);
  if (static_cast<int>(v.size()) != n) {
    throw InputError(flag + ": expected " + std::to_string(n) + " comma-separated numbers, got " +
                     std::to_string(v.size()));
  }
  for (int i = 0; i < n; ++i) {
    if (!(v[i] > 0)) throw InputError(flag + ": entries must be > 0 (log-scale search)");
    out_log10[i] = std::log10(v[i]);
  }
}

void ParseRange(const std::string& flag, const std::string& text, double* lo, double* hi) {
  if (text.empty()) return;
  const std::vector<double> v = ParseNumberList(flag, text);
  if (v.size() != 2) throw InputError(flag + ": expected LOW,HIGH");
  *lo = v[0];
  *hi = v[1];
}

// m:ss (h:mm:ss past an hour); "--:--" when unknown or beyond 100 days (an
// ETA of a huge budget must not overflow an int).
std::string Clock(double s) {
  if (!std::isfinite(s) || s < 0 || s > 100.0 * 86400) return "--:--";
  const long long t = static_cast<long long>(s);
  char buf[48];
  if (t >= 3600) {
    std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", t / 3600, (t / 60) % 60, t % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%lld:%02lld", t / 60, t % 60);
  }
  return buf;
}

// The outputs and the summary of a finished tuning. When no evaluation
// succeeded, nothing was tuned: exit 1 and no controller is written.
int WriteTuneOutputs(const TuneArgs& a, const TuningResult& r, std::ostream& out) {
  bool any_success = false;
  for (const ScenarioCost& s : r.best_metrics) any_success = any_success || s.ok;
  if (!any_success) {
    std::fprintf(stderr,
                 "trms tune: failed: the best candidate's closed loop failed on every "
                 "scenario: nothing tuned, %s not written\n",
                 a.out.c_str());
    for (const ScenarioCost& s : r.start_metrics) {
      if (!s.ok) {
        std::fprintf(stderr, "  %s: %s\n", s.scenario.c_str(), s.failure.c_str());
      }
    }
    return kExitFailed;
  }
  const RobustnessCheck& rc = r.robustness_check;
  if (rc.performed && !rc.regressions.empty()) {
    std::fprintf(stderr,
                 "trms tune: robustness check: the search's best fails where the start succeeds "
                 "(%zu of %zu plant x scenario runs, e.g. %s on %s: %s); returning %s\n",
                 rc.regressions.size(), rc.plants.size() * r.start_metrics.size(),
                 rc.regressions.empty() ? "-" : rc.regressions[0].scenario.c_str(),
                 rc.regressions.empty() ? "-" : rc.regressions[0].plant.c_str(),
                 rc.regressions.empty() ? "-" : rc.regressions[0].failure.c_str(),
                 rc.returned == "start"
                     ? "the start controller"
                     : ("the " + std::to_string(rc.returned_rank + 1) + "th best candidate, which does not")
                           .c_str());
  }
  OutputTransaction outputs;  // the controller, the report and the plot, or none
  SaveControllerConfig(a.out, r.best,
                       {"Tuned by trms tune from " + a.controller + " (objective " +
                            FormatDouble(r.start_cost) + " -> " + FormatDouble(r.best_cost) + ", " +
                            std::to_string(r.evaluations) + " evaluations, seed " +
                            std::to_string(a.seed) + ")"});
  WriteTuningReport(r, a.report, a.plots);
  outputs.Commit();
  Print(out, "trms tune: objective %.6g -> %.6g (%.1f %% better) in %lld evaluations, %.1f s "
              "(%s)\n",
              r.start_cost, r.best_cost, r.improvement_percent,
              static_cast<long long>(r.evaluations), r.wall_seconds, r.stop_reason.c_str());
  Print(out, "  failed candidates: %lld of %lld (%.1f %%)\n",
        static_cast<long long>(r.failed_evaluations), static_cast<long long>(r.evaluations),
        r.evaluations > 0 ? 100.0 * static_cast<double>(r.failed_evaluations) /
                                static_cast<double>(r.evaluations)
                          : 0.0);
  auto rmse = [](const ScenarioCost& s, int ch) {
    if (!s.ok) return std::string("failed");
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", s.rmse_after[ch]);
    return std::string(buf);
  };
  for (size_t i = 0; i < r.best_metrics.size(); ++i) {
    const ScenarioCost& s0 = r.start_metrics[i];
    const ScenarioCost& s1 = r.best_metrics[i];
    Print(out, "  %-12s rmse after transient alpha_v %s -> %s rad, alpha_h %s -> %s rad\n",
                s1.scenario.c_str(), rmse(s0, 0).c_str(), rmse(s1, 0).c_str(),
                rmse(s0, 1).c_str(), rmse(s1, 1).c_str());
  }
  if (rc.performed) {
    Print(out, "  robustness check on %zu plants (nominal + %zu perturbed) x %zu scenarios: %s\n",
          rc.plants.size(), rc.plants.size() - 1, r.start_metrics.size(),
          rc.returned == "best"       ? "the best candidate fails nowhere the start succeeds"
          : rc.candidates_checked == 0 ? "no candidate beat the start"
          : rc.returned == "start"     ? "every candidate checked fails where the start succeeds: "
                                         "returned the start"
                                       : "returned a candidate that passes");
  }
  Print(out, "  tuned controller: %s%s%s\n", a.out.c_str(),
              a.report.empty() ? "" : ", report: ", a.report.c_str());
  return kExitOk;
}

}  // namespace

int RunTune(const TuneArgs& a, std::ostream& out, TuningResult* result_out) {
  MpiSession mpi;
  if (a.mpi) mpi = MpiBegin();
  const bool root = mpi.rank == 0;
  const Parameters model = LoadParameters(a.model);
  const ControllerConfig start = LoadControllerConfig(a.controller);
  std::vector<Scenario> scenarios;
  for (const auto& s : a.scenarios) scenarios.push_back(LoadScenario(s));
  // Every output checked before any work (README "Exit codes and outputs").
  OutputPlan plan;
  plan.Input("--model", a.model);
  plan.Input("--controller", a.controller);
  plan.Input("--report-from", a.report_from);
  for (const Scenario& s : scenarios) AddScenarioInputs(s, &plan);
  plan.File("--out", a.out);
  plan.File("--report", a.report);
  plan.Folder("--plots", a.plots);
  plan.Check();
  TuningOptions o;
  o.budget = a.budget;
  o.time_limit_s = a.time_limit;
  o.threads = ClampThreads("--threads", a.threads);
  for (const Scenario& s : scenarios) CheckScenarioSteps(s, start.delta, a.controller);
  o.seed = a.seed;
  o.effort_weight = a.effort_weight;
  o.sigma0 = a.sigma0;
  o.population = a.population;
  o.restarts = a.restarts;
  // Robust by default: the nominal plant plus K perturbed ones (the report's
  // covariance, else the +-15 % corners), and the guard after the search.
  o.robust = a.robust >= 0 ? a.robust : (a.nominal ? 0 : kDefaultRobustPlants);
  if (!a.nominal) {
    o.include_nominal = true;
    o.robustness_check = true;
    if (a.report_from.empty()) o.family = PlantFamily::kCorners;
  }
  if (a.cost == "iae") o.cost = TrackingCost::kIae;
  else if (a.cost != "ise") throw InputError("--cost: '" + a.cost + "' (expected ise or iae)");
  if (a.robust_stat == "worst") o.robust_statistic = RobustStatistic::kWorst;
  else if (a.robust_stat != "mean") {
    throw InputError("--robust-stat: '" + a.robust_stat + "' (expected mean or worst)");
  }
  if (!a.report_from.empty()) {
    o.distribution = LoadPlantDistribution(a.report_from);
    CheckSameInput(model, a.model, o.distribution->estimate, a.report_from);
  }
  for (const Scenario& s : scenarios) {
    if (s.plant) CheckSameInput(model, a.model, *s.plant, s.plant_path);
  }
  LoadTuningBounds(a.controller, &o.bounds);  // the file's section; flags override it
  ParseBounds("--q-min", a.q_min, kNx, o.bounds.log10_q_lower);
  ParseBounds("--q-max", a.q_max, kNx, o.bounds.log10_q_upper);
  ParseBounds("--r-min", a.r_min, kNu, o.bounds.log10_r_lower);
  ParseBounds("--r-max", a.r_max, kNu, o.bounds.log10_r_upper);
  ParseRange("--mu-range", a.mu_range, &o.bounds.mu_lower, &o.bounds.mu_upper);
  ParseRange("--gamma-range", a.gamma_range, &o.bounds.gamma_lower, &o.bounds.gamma_upper);
  if (scenarios.empty()) throw InputError("tune: no scenario given (--scenario S.yaml)");
  TuningOptions resolved = o;
  resolved.bounds.Resolve(start);
  std::string why;
  // The bounds come from the start file's tuning: section (and the flags).
  if (!resolved.bounds.IsValid(&why)) throw InputError(a.controller + ": tuning: " + why);
  if (!resolved.IsValid(&why)) throw InputError(why);
  const std::vector<Parameters> plants = TuningPlants(resolved, model);
  const CandidateFunction cost = [&](const Eigen::VectorXd& z) {
    return CandidateCost(model, start, scenarios, plants, resolved, z);
  };
  if (a.mpi && !root) {
    MpiServeWorker(cost, o.threads);
    const int rc = MpiBroadcastInt(0);
    MpiEnd();
    return rc;
  }
  GenerationEvaluator evaluator;
  if (a.mpi) evaluator = MpiGenerationEvaluator(cost, o.threads);
  TuningResult r;
  try {
    r = Tune(model, start, scenarios, o, evaluator, [&](const TuningProgress& p) {
      if (a.quiet) return;
      std::fprintf(stderr,
                   "trms tune: gen %4lld  evals %5lld/%lld  best %.5g  median %.5g  sigma %.3g  "
                   "elapsed %s  ETA %s\n",
                   static_cast<long long>(p.generation), static_cast<long long>(p.evaluations),
                   static_cast<long long>(a.budget), p.best, p.median, p.sigma,
                   Clock(p.elapsed_s).c_str(), Clock(p.eta_s).c_str());
    });
  } catch (...) {
    if (a.mpi) {
      MpiStopWorkers();
      MpiBroadcastInt(kExitError);
      MpiEnd();
    }
    throw;
  }
  if (a.mpi) MpiStopWorkers();
  if (result_out) *result_out = r;
  const int rc = WriteTuneOutputs(a, r, out);
  if (a.mpi) {
    MpiBroadcastInt(rc);
    MpiEnd();
  }
  return rc;
}

void RegisterTune(CLI::App& app, CommandRegistry& registry) {
  auto a = std::make_shared<TuneArgs>();
  CLI::App* sub = app.add_subcommand(
      "tune", "Auto-tune Q, R, mu, gamma of the adaptive RH-LQR by closed-loop CMA-ES");
  sub->add_option("--model", a->model, "Controller's model parameters (YAML)")->required();
  sub->add_option("--controller", a->controller, "Start controller (YAML, type rh_lqr)")
      ->required();
  sub->add_option("--scenario", a->scenarios, "Scenario file (YAML); repeatable")->required();
  sub->add_option("--budget", a->budget, "Evaluations (candidate controllers)")
      ->capture_default_str();
  sub->add_option("--time-limit", a->time_limit, "Wall-time limit [s] (0: none)")
      ->capture_default_str();
  sub->add_option("--threads", a->threads, "Threads per process (0: all cores)")
      ->capture_default_str();
  sub->add_option("--seed", a->seed, "Seed of the optimiser and of the robust plants")
      ->check(SeedValidator())
      ->capture_default_str();
  sub->add_option("--robust", a->robust,
                  "K perturbed plants every candidate is also scored on: drawn from --report-from's "
                  "covariance, else the +-15 % corner family (default " +
                      std::to_string(kDefaultRobustPlants) + "; with --nominal: 0, and K plants "
                      "from --report-from replace the nominal one, as before)");
  sub->add_flag("--nominal", a->nominal,
                "Score on the nominal plant only, no robustness check (the behaviour before "
                "robust-by-default)");
  sub->add_option("--robust-stat", a->robust_stat, "mean or worst cost over the robust plants")
      ->capture_default_str();
  sub->add_option("--report-from", a->report_from, "Identification report (trms identify --report)");
  sub->add_flag("--mpi", a->mpi, "Distribute the evaluations over MPI ranks (mpirun -np N)");
  sub->add_option("--cost", a->cost, "Tracking cost after the transient: ise or iae")
      ->capture_default_str();
  sub->add_option("--effort-weight", a->effort_weight, "Weight of the normalised control effort")
      ->capture_default_str();
  sub->add_option("--population", a->population, "CMA-ES population (0: 4 + 3 ln 10 = 10)")
      ->capture_default_str();
  sub->add_option("--sigma0", a->sigma0, "Initial CMA-ES step in the normalised box (0, 1]")
      ->capture_default_str();
  sub->add_option("--restarts", a->restarts, "IPOP restarts")->capture_default_str();
  sub->add_option("--q-min", a->q_min, "Lower bounds of Q's diagonal (6 numbers; default start/1000)");
  sub->add_option("--q-max", a->q_max, "Upper bounds of Q's diagonal (6 numbers; default start*1000)");
  sub->add_option("--r-min", a->r_min, "Lower bounds of R's diagonal (2 numbers; default start/1000)");
  sub->add_option("--r-max", a->r_max, "Upper bounds of R's diagonal (2 numbers; default start*1000)");
  sub->add_option("--mu-range", a->mu_range, "mu bounds LOW,HIGH (default 0.5,0.999)");
  sub->add_option("--gamma-range", a->gamma_range, "gamma bounds LOW,HIGH (default 1.05,10)");
  sub->add_option("--out", a->out, "Tuned controller file (YAML)")->required();
  sub->add_option("--report", a->report, "Tuning report (JSON)");
  sub->add_option("--plots", a->plots, "Folder for the convergence plot");
  sub->add_flag("--quiet", a->quiet, "No progress on stderr");
  registry.Add(sub, [a]() { return RunTune(*a, std::cout); });
}

}  // namespace trms::app
