#include "trms/tuning_report.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "trms/io.h"
#include "trms/plot.h"

namespace trms {

namespace {

nlohmann::json ControllerJson(const ControllerConfig& c) {
  nlohmann::json j;
  std::vector<double> q, r;
  for (int i = 0; i < kNx; ++i) q.push_back(c.Q(i, i));
  for (int i = 0; i < kNu; ++i) r.push_back(c.R(i, i));
  j["Q_diagonal"] = q;
  j["R_diagonal"] = r;
  j["mu"] = c.mu;
  j["gamma"] = c.gamma;
  j["R_min"] = c.R_min;
  j["R_max"] = c.R_max;
  j["c_hat_filter"] = c.c_hat_filter;
  j["reference_mode"] = ReferenceModeName(c.reference_mode);
  j["reference_filter"] = c.reference_filter;
  return j;
}

nlohmann::json MetricsJson(const std::vector<ScenarioCost>& rows) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& r : rows) {
    nlohmann::json s;
    s["ok"] = r.ok;
    s["failure"] = r.ok ? nlohmann::json() : nlohmann::json(r.failure);
    s["cost"] = r.cost;
    if (r.ok) {
      s["rmse_after_transient"] = {{"alpha_v", r.rmse_after[0]}, {"alpha_h", r.rmse_after[1]}};
      s["ise_after_transient"] = {{"alpha_v", r.ise_after[0]}, {"alpha_h", r.ise_after[1]}};
      s["iae_after_transient"] = {{"alpha_v", r.iae_after[0]}, {"alpha_h", r.iae_after[1]}};
      s["effort_after_transient"] = {{"tau_m", r.effort_after[0]}, {"tau_t", r.effort_after[1]}};
    }
    j[r.scenario] = s;
  }
  return j;
}

}  // namespace

nlohmann::json TuningResultToJson(const TuningResult& r) {
  nlohmann::json j;
  j["start_cost"] = r.start_cost;
  j["best_cost"] = r.best_cost;
  j["improvement_percent"] = r.improvement_percent;
  j["evaluations"] = r.evaluations;
  j["wall_seconds"] = r.wall_seconds;
  j["stop_reason"] = r.stop_reason;
  // Candidates whose closed loop failed (diverged, CVODE failure, invalid):
  // how much of the budget the search spent on failures.
  const int64_t searched = std::max<int64_t>(1, r.evaluations);
  j["failed_evaluations"] = {
      {"count", r.failed_evaluations},
      {"share", static_cast<double>(r.failed_evaluations) / static_cast<double>(searched)}};
  // The guard (robust-by-default tuning): the search's best against the start
  // on the nominal and perturbed plants x every tuning scenario.
  if (r.robustness_check.performed) {
    const RobustnessCheck& c = r.robustness_check;
    nlohmann::json reg = nlohmann::json::array();
    for (const PlantScenarioOutcome& o : c.regressions) {
      reg.push_back({{"plant", o.plant}, {"scenario", o.scenario}, {"failure", o.failure}});
    }
    j["robustness_check"] = {{"plants", c.plants},
                             {"start_failures", c.start_failures},
                             {"best_regressions", reg},
                             {"candidates_checked", c.candidates_checked},
                             {"returned", c.returned},
                             {"returned_rank", c.returned_rank}};
  }
  nlohmann::json gens = nlohmann::json::array();
  for (size_t i = 0; i < r.history.size(); ++i) {
    const auto& g = r.history[i];
    gens.push_back({{"generation", g.generation}, {"evaluations", g.evaluations},
                    {"best", g.best_cost}, {"median", g.median_cost},
                    {"best_so_far", g.best_so_far}, {"sigma", g.sigma},
                    {"failed", i < r.failed_per_generation.size() ? r.failed_per_generation[i] : 0}});
  }
  j["generations"] = gens;
  j["start"] = ControllerJson(r.start);
  j["tuned"] = ControllerJson(r.best);
  j["metrics"]["start"] = MetricsJson(r.start_metrics);
  j["metrics"]["tuned"] = MetricsJson(r.best_metrics);
  return j;
}

void WriteTuningReport(const TuningResult& r, const std::string& json_path,
                       const std::string& plots_dir) {
  if (!json_path.empty()) {
    WriteFileAtomically(json_path, TuningResultToJson(r).dump(2) + "\n");
  }
  if (plots_dir.empty() || r.history.empty() || !GnuplotAvailable()) return;
  MakeDirectories(plots_dir);
  namespace fs = std::filesystem;
  const std::string csv = (fs::path(plots_dir) / "convergence.csv").string();
  std::ostringstream out;
  out << "evaluations,best,median,best_so_far,sigma\n";
  // Failed candidates cost >= kFailurePenalty: written as NaN (gnuplot leaves
  // a gap), so a generation of failures does not squash the log axis.
  auto cost = [](double c) { return c >= kFailurePenalty ? std::string("NaN") : FormatDouble(c); };
  for (const auto& g : r.history) {
    out << g.evaluations << "," << cost(g.best_cost) << "," << cost(g.median_cost) << ","
        << cost(g.best_so_far) << "," << FormatDouble(g.sigma) << "\n";
  }
  WriteFileAtomically(csv, out.str());
  Figure fig;
  char title[160];
  std::snprintf(title, sizeof title,
                "trms tune: convergence (objective %.4g -> %.4g, %.1f %% better; failed "
                "candidates not drawn)",
                r.start_cost, r.best_cost, r.improvement_percent);
  fig.title = title;
  fig.xlabel = "evaluations";
  PlotPanel costs;
  costs.ylabel = "objective J";
  costs.log_y = true;
  costs.lines.push_back({csv, 1, 4, "best so far", "lines lw 2", ""});
  costs.lines.push_back({csv, 1, 2, "generation best", "points pt 7 ps 0.5", ""});
  costs.lines.push_back({csv, 1, 3, "generation median", "lines dt 2", ""});
  costs.hlines = {r.start_cost};
  PlotPanel sigma;
  sigma.ylabel = "CMA-ES step size";
  sigma.log_y = true;
  sigma.lines.push_back({csv, 1, 5, "sigma", "lines", ""});
  fig.panels = {costs, sigma};
  RenderFigure(fig, (fs::path(plots_dir) / "convergence.png").string());
}

}  // namespace trms
