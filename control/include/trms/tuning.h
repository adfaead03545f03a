// Auto-tuning of the adaptive RH-LQR (`trms tune`): Q, R, mu, gamma, the
// bounds R_min, R_max of R's scale, c_hat_filter and reference_filter chosen
// by CMA-ES (cmaes.h) over closed-loop simulations of the scenarios.
//
// Decision variables (all mapped linearly from a normalised box [0, 1]^n, so
// one CMA-ES step size fits every coordinate):
//   log10 Q_ii (6), log10 R_ii (2), mu in (0, 1), gamma > 1,
//   log10 R_min (<= 0), log10 R_max (>= 0), c_hat_filter [s], reference_filter [s],
//   and with an estimator (controller key `estimator`) the log10 of its noise
//   settings: every process_noise entry of the start that is > 0 (states, then
//   d_v, d_h; an entry of 0 stays 0), with `disturbance_model:
//   integrated_random_walk` every disturbance_rate_noise entry > 0 (d_v, d_h),
//   then measurement_noise of each measured
//   channel (NumTuned(start) variables in all).
// Bounds: TuningBounds (defaults: Q and R within 3 decades of the start's
// diagonal, mu in [0.5, 0.999], gamma in [1.05, 10], R_min in [min(0.1,
// start), 1], R_max in [1, max(100, start)], c_hat_filter and
// reference_filter in [0, max(0.5 s, 2 start)], the estimator's process noise
// within 2 decades and its measurement noise within 1 decade of the start's). The search starts at the
// start controller (clipped into the box). Everything not tuned
// comes from the start controller. An off-diagonal Q or R in the start file
// keeps its correlation structure: the tuner scales rows/columns,
// Q = S Q0 S with S = diag(sqrt(q_i / Q0_ii)).
//
// Objective (lower is better), over scenarios s and axes a in {alpha_v, alpha_h}:
//   J = (1 / (2 S)) sum_{s,a} ISE_after(s, a) / N(s, a)
//       + effort_weight (1 / (2 S)) sum_{s,i} effort_after(s, i) / E(s, i)
// with ISE (or IAE, by option) after each scenario's transient, normalised by
// the reference's own energy N(s, a) = max(int w_a^2 dt, T (0.01 rad)^2) (for
// IAE: max(int |w_a| dt, T 0.01 rad)) so axes and scenarios are comparable,
// and effort int u_i^2 dt normalised by the input box, E = T max(|u_min|,
// |u_max|)^2. A failed run (CVODE failure, divergence, non-finite metric)
// costs kFailurePenalty (2 - t_fail / T): finite, above any regular cost
// (regular costs are capped below 1e6), and worse the earlier it fails.
// Robust tuning averages (or takes the worst of) J over K plants drawn from an
// identification report (plant_sampler.h) or of the ±15 % corner family
// (robust_tuning.h), with the nominal plant among them when include_nominal;
// a candidate failing on any plant is a failure (the worst of its failure
// costs), so failed_evaluations counts it.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "trms/closed_loop.h"
#include "trms/cmaes.h"
#include "trms/controller_config.h"
#include "trms/plant_sampler.h"
#include "trms/scenario.h"

namespace trms {

// 6 Q + 2 R + mu + gamma + R_min + R_max + c_hat_filter + reference_filter
constexpr int kNumTuned = 14;
// kNumTuned plus the estimator's tuned noise settings (see above).
int NumTuned(const ControllerConfig& start);
constexpr double kFailurePenalty = 1e6;
// The default CMA-ES population: Hansen's 4 + 3 ln n for the 10 variables of
// Q, R, mu, gamma, kept at 10 for the 14 of today's vector (his formula gives
// 11) so a budget stays a whole number of the same generations.
constexpr int kDefaultTuningPopulation = 10;
// `trms tune`'s perturbed plants without --nominal (robust_tuning.h).
constexpr int kDefaultRobustPlants = 2;

struct TuningBounds {
  // log10 bounds of the Q and R diagonals; NaN: start's value -/+ 3 decades.
  double log10_q_lower[kNx], log10_q_upper[kNx];
  double log10_r_lower[kNu], log10_r_upper[kNu];
  double mu_lower = 0.5, mu_upper = 0.999;
  double gamma_lower = 1.05, gamma_upper = 10.0;
  // log10 bounds of R_min and R_max, linear ones of the filters [s]; NaN:
  // the defaults above, widened to contain the start's value.
  double log10_r_min_lower, log10_r_min_upper;
  double log10_r_max_lower, log10_r_max_upper;
  double c_hat_filter_lower, c_hat_filter_upper;
  double reference_filter_lower, reference_filter_upper;
  // log10 bounds of the estimator's noise std devs (process: states then
  // d_v, d_h; measurement: per state index); NaN: see above.
  double log10_process_noise_lower[kNz], log10_process_noise_upper[kNz];
  // With `disturbance_model: integrated_random_walk`: of its
  // disturbance_rate_noise (d_v, d_h).
  double log10_disturbance_rate_noise_lower[kNd], log10_disturbance_rate_noise_upper[kNd];
  double log10_measurement_noise_lower[kNx], log10_measurement_noise_upper[kNx];
  TuningBounds();
  // Fills NaN entries from the start controller.
  void Resolve(const ControllerConfig& start);
  bool IsValid(std::string* why) const;
};

// Reads the optional `tuning` section of a controller file into `bounds`
// (entries it does not give are left as they are):
//   tuning:
//     Q_lower: [6 numbers > 0]   Q_upper: [6 numbers > 0]   # diagonal of Q (searched in log10)
//     R_lower: [2 numbers > 0]   R_upper: [2 numbers > 0]   # diagonal of R0
//     mu:      [low, high]       gamma:   [low, high]
//     R_min:   [low, high]       # 0 < low < high <= 1 (searched in log10)
//     R_max:   [low, high]       # 1 <= low < high (searched in log10)
//     c_hat_filter: [low, high]  reference_filter: [low, high]   # [s], 0 <= low < high <= 1000
//     process_noise: {STATE: [low, high], ...}      # estimator noise std devs, > 0 (log10);
//     disturbance_rate_noise: {d_v: [low, high], d_h: [low, high]}   # same, of d' (default
//                                # 2 decades around the start's, like process_noise)
//     measurement_noise: {CHANNEL: [low, high], ...}   # STATE also d_v, d_h
// Throws InputError naming file:line and the key for unknown keys, lists of
// the wrong length and non-positive Q/R bounds; the ordering of the bounds is
// checked later by TuningBounds::IsValid. No section: nothing changes.
void LoadTuningBounds(const std::string& controller_path, TuningBounds* bounds);

enum class TrackingCost { kIse, kIae };
enum class RobustStatistic { kMean, kWorst };
// Where the `robust` perturbed plants come from: seeded draws from
// `distribution` (an identification report's covariance), or the
// deterministic ±`family_spread` corner family (robust_tuning.h).
enum class PlantFamily { kDistribution, kCorners };

struct TuningOptions {
  TuningBounds bounds;
  TrackingCost cost = TrackingCost::kIse;
  double effort_weight = 0.0;
  int64_t budget = 1500;          // evaluations (candidates), >= the population size
  double time_limit_s = 0;        // 0: none; stops after the generation that passes it
  int threads = 0;                // 0: all cores
  uint64_t seed = 1;
  int population = 0;             // CMA-ES lambda; 0: kDefaultTuningPopulation
  // In the normalised box: 0.1 is 0.6 decades of Q and R. Hansen's usual
  // 0.2-0.3 of the range started most first-generation candidates far off
  // the (already reasonable) start: 40 evaluations on fig4+fig5 found nothing
  // better with 0.2, while 0.1 gained 36 % in 300 (both measured).
  double sigma0 = 0.1;
  int stagnation_generations = 30;
  int restarts = 0;
  int robust = 0;                 // K plants; 0: the nominal plant only
  RobustStatistic robust_statistic = RobustStatistic::kMean;
  std::optional<PlantDistribution> distribution;  // required when robust > 0 with kDistribution
  PlantFamily family = PlantFamily::kDistribution;
  double family_spread = 0.15;    // kCorners: the constants' factors 1 -/+ spread
  // Robust by default (`trms tune` without --nominal sets both): the nominal
  // plant is scored too, next to the `robust` perturbed ones, and after the
  // search the guard (robust_tuning.h) checks the tuned controller against
  // the start on them. The library's defaults (false) are `--nominal`.
  bool include_nominal = false;
  bool robustness_check = false;
  ClosedLoopOptions closed_loop;
  bool IsValid(std::string* why) const;
};

// Decision vector <-> controller.
ControllerConfig ConfigFromDecision(const ControllerConfig& start, const TuningBounds& b,
                                    const Eigen::VectorXd& normalised);
Eigen::VectorXd DecisionFromConfig(const ControllerConfig& config, const TuningBounds& b);

// One scenario's closed-loop figures for a controller on a plant.
struct ScenarioCost {
  std::string scenario;
  bool ok = false;
  std::string failure;
  double cost = 0;                    // this scenario's share of J (before the 1/(2S) average)
  double rmse_after[kNy] = {0, 0};    // [rad]
  double ise_after[kNy] = {0, 0};
  double iae_after[kNy] = {0, 0};
  double effort_after[kNu] = {0, 0};
};

// J for `config` on the scenarios (and K plants when robust); `per_scenario`
// (optional) receives the nominal-plant figures.
double EvaluateTuningObjective(const Parameters& model, const ControllerConfig& config,
                               const std::vector<Scenario>& scenarios,
                               const std::vector<Parameters>& plants,
                               const TuningOptions& options,
                               std::vector<ScenarioCost>* per_scenario = nullptr);

// The plants every candidate is evaluated on when robust: K seeded draws from
// options.distribution; none otherwise (each scenario's own plant, else the
// model).
std::vector<Parameters> TuningPlants(const TuningOptions& options);
// The same for either family (kCorners perturbs `model`).
std::vector<Parameters> TuningPlants(const TuningOptions& options, const Parameters& model);

// One (plant, scenario) run of a controller: did the closed loop succeed?
struct PlantScenarioOutcome {
  std::string plant, scenario;
  bool ok = false;
  std::string failure;
};

// The guard's verdict (TUNE.json `robustness_check`).
struct RobustnessCheck {
  bool performed = false;
  std::vector<std::string> plants;                // "nominal" first
  int start_failures = 0;                         // (plant, scenario) pairs the start fails
  std::vector<PlantScenarioOutcome> regressions;  // of the search's best, where the start succeeds
  int candidates_checked = 0;                     // the best one included
  // "best": the search's best passed; "candidate": the best failed and the
  // `returned_rank`-th best (0-based) that does not was returned; "start":
  // none of the candidates checked passed, the start is returned.
  std::string returned = "best";
  int returned_rank = 0;
};

struct TuningProgress {
  int64_t generation = 0, evaluations = 0;
  double best = 0, median = 0, sigma = 0, elapsed_s = 0, eta_s = 0;
};

// Evaluates a whole generation: the default is threads on this machine; the
// MPI driver (tune_mpi.h) passes one that spreads it over ranks.
using GenerationEvaluator =
    std::function<std::vector<double>(const std::vector<Eigen::VectorXd>& candidates)>;

struct TuningResult {
  ControllerConfig start, best;
  double start_cost = 0, best_cost = 0, improvement_percent = 0;
  int64_t evaluations = 0, generations = 0;
  double wall_seconds = 0;
  std::string stop_reason;
  std::vector<CmaesGenerationRecord> history;
  // Candidates whose closed loop failed on some scenario or plant (cost >=
  // kFailurePenalty: divergence, CVODE failure, non-finite metric, invalid
  // config), in all and per generation (history's order).
  int64_t failed_evaluations = 0;
  std::vector<int> failed_per_generation;
  std::vector<ScenarioCost> start_metrics, best_metrics;
  RobustnessCheck robustness_check;  // performed only when options.robustness_check
};

TuningResult Tune(const Parameters& model, const ControllerConfig& start,
                  const std::vector<Scenario>& scenarios, const TuningOptions& options,
                  const GenerationEvaluator& evaluator = GenerationEvaluator(),
                  const std::function<void(const TuningProgress&)>& progress = {});

// The per-candidate objective the evaluators call (normalised decision vector).
double CandidateCost(const Parameters& model, const ControllerConfig& start,
                     const std::vector<Scenario>& scenarios, const std::vector<Parameters>& plants,
                     const TuningOptions& options, const Eigen::VectorXd& normalised);

}  // namespace trms
