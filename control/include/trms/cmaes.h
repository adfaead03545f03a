// CMA-ES in ask/tell form: the optimiser behind `trms tune` (issue 6).
//
// Algorithm: the (mu/mu_w, lambda)-CMA-ES of
//   N. Hansen, "The CMA Evolution Strategy: A Tutorial", arXiv:1604.00772
//   (cited below as [T]; the algorithm summary of Appendix A, defaults of Table 1),
// i.e. weighted recombination of the mu best of lambda samples, cumulative
// step-size adaptation (CSA) and the rank-one + rank-mu covariance update,
// with the negative ("active") weights of Table 1 on by default. One
// generation, with z_k ~ N(0, I), C = B D^2 B', k = 1..lambda:
//
//   y_k = B D z_k,   x_k = m + sigma y_k                              (sampling)
//   <y>_w = sum_{i<=mu} w_i y_{i:lambda}                              (order by cost)
//   m     <- m + c_m sigma <y>_w,  c_m = 1
//   p_s   <- (1 - c_s) p_s + sqrt(c_s (2 - c_s) mu_eff) C^{-1/2} <y>_w
//   sigma <- sigma exp((c_s / d_s) (|p_s| / E|N(0,I)| - 1))
//   h_s    = [ |p_s| / sqrt(1 - (1 - c_s)^{2(g+1)}) < (1.4 + 2/(n+1)) E|N(0,I)| ]
//   p_c   <- (1 - c_c) p_c + h_s sqrt(c_c (2 - c_c) mu_eff) <y>_w
//   C     <- (1 + c_1 delta(h_s) - c_1 - c_mu sum_j w_j) C + c_1 p_c p_c'
//            + c_mu sum_{i=1..lambda} w_i^o y_{i:lambda} y_{i:lambda}'
//   with w_i^o = w_i (w_i >= 0) or w_i n / |C^{-1/2} y_{i:lambda}|^2 (w_i < 0),
//   delta(h_s) = (1 - h_s) c_c (2 - c_c), E|N(0,I)| ~ sqrt(n)(1 - 1/(4n) + 1/(21 n^2)).
//
// Default strategy parameters ([T] Table 1; n = dimension):
//   lambda = 4 + floor(3 ln n), mu = floor(lambda / 2),
//   w'_i = ln((lambda + 1)/2) - ln i, mu_eff = (sum_{i<=mu} w'_i)^2 / sum_{i<=mu} w'_i^2,
//   c_s = (mu_eff + 2) / (n + mu_eff + 5),
//   d_s = 1 + 2 max(0, sqrt((mu_eff - 1)/(n + 1)) - 1) + c_s,
//   c_c = (4 + mu_eff/n) / (n + 4 + 2 mu_eff/n),
//   c_1 = 2 / ((n + 1.3)^2 + mu_eff),
//   c_mu = min(1 - c_1, 2 (1/4 + mu_eff + 1/mu_eff - 2) / ((n + 2)^2 + mu_eff)),
//   w_i = w'_i / sum_{w'>0} w'                 for w'_i >= 0,
//   w_i = a^- w'_i / sum_{w'<0} |w'|           for w'_i < 0, with
//   a^- = min(1 + c_1/c_mu, 1 + 2 mu_eff^- / (mu_eff + 2), (1 - c_1 - c_mu)/(n c_mu)).
// With active_covariance = false the negative weights are 0 (the classic
// positive-weights rank-mu update).
//
// Why our own implementation: Debian (bookworm) packages no ask/tell CMA-ES
// for C++. `apt-cache search cma-es` finds only python3-cmaes (Python);
// libcmaes is not packaged; libpagmo-dev (pagmo 2.18) has a CMA-ES, but it is
// an evolve(population) loop that evaluates one candidate at a time (batch
// fitness evaluation for its cmaes arrived in pagmo 2.19), follows the 2006
// review's parameters, and clips bounds. The tuner needs each generation's
// candidates handed out for parallel (threads) or distributed (MPI)
// evaluation, so this is a compact implementation of [T].
//
// Box constraints. A coordinate with bounds [l, u] is searched through the
// smooth, periodic "reflection" map T of an unbounded internal coordinate
// (the approach of the linear-quadratic box transformation in Hansen's pycma,
// cma.transformations.BoxConstraintsLinQuadTransformation; our own margins):
// with margin a = (u - l)/20,
//   T(x) = x                                  on [l + a, u - a]   (identity)
//   T(x) = l + (x - (l - a))^2 / (4a)         on [l - a, l + a]
//   T(x) = u - ((u + a) - x)^2 / (4a)         on [u - a, u + a]
// and T is continued by mirroring at l - a and u + a (period 2(u - l + 2a)).
// T is C^1, maps R onto [l, u], has |T'| <= 1, and reaches a bound at an
// interior point of its domain (T' = 0 there), so an optimum on a bound is a
// smooth, interior minimum of f(T(x)) and CMA-ES converges to it as it would
// to any other. The distribution (m, sigma, C) lives in internal coordinates;
// Ask() hands out T(x_k), always inside the box, so every evaluated point is
// feasible and no penalty needs scaling against the cost. tol_x is measured in
// internal coordinates, which bounds the spread in box coordinates (|T'| <= 1).
//
// Costs. A cost may be any finite value (huge finite penalties rank failures)
// or +inf (ranked last; ties keep the candidate order). A NaN cost, or -inf,
// is a bug in the objective (issue 6: "never NaN") and aborts Tell with
// TRMS_DEMAND: ranking a NaN silently would hide it.
//
// Determinism. The candidates depend only on the options (seed included),
// x0, and the costs told. Normal deviates come from std::mt19937_64 (fully
// specified by the C++ standard) through our own Box-Muller transform (not
// std::normal_distribution, whose algorithm is implementation-defined), so
// the stream is the same with any standard library; the remaining
// platform dependence is the last-ulp behaviour of std::log/std::cos and of
// the eigensolver. A parallel evaluator that places costs by index
// (EvaluateParallel below) gives identical runs whatever the thread count.
//
// Restarts (IPOP, A. Auger and N. Hansen, "A Restart CMA Evolution Strategy
// With Increasing Population Size", CEC 2005): when a run ends on a local
// criterion (tol_fun, tol_x, stagnation, condition, no effect, sigma blow-up)
// and restarts remain, a new run starts from x0 with sigma0 and lambda doubled;
// the random stream continues. Budgets (evaluations, generations) are totals
// over all runs; best_x/best_cost are over all runs.
//
// The eigendecomposition of C (Eigen::SelfAdjointEigenSolver) is done after
// every generation: O(n^3) is negligible next to a closed-loop simulation for
// the dimensions trms tunes (n ~ 10), so [T]'s lazy update is not needed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace trms {

enum class CmaesStop {
  kNone,            // still running
  kMaxEvaluations,  // another generation would exceed max_evaluations
  kMaxGenerations,  // generation() reached max_generations
  kTargetCost,      // best_cost() <= target_cost
  kTolFun,          // cost range over recent generations < tol_fun   (local)
  kTolX,            // sigma max(sqrt(C_ii), |p_c,i|) < tol_x for all i  (local)
  kStagnation,      // no better cost in stagnation_generations         (local)
  kConditionCov,    // cond(C) > max_condition or C lost definiteness    (local)
  kNoEffect,        // 0.1 sigma along an axis / 0.2 sigma on a coordinate leaves m unchanged (local)
  kTolUpSigma,      // sigma > 1e20 sigma0 or not finite                 (local)
};
const char* CmaesStopName(CmaesStop s);  // "none", "max_evaluations", ...
// Local criteria end a run and may trigger an IPOP restart; the others end the optimisation.
bool IsLocalCmaesStop(CmaesStop s);

struct CmaesOptions {
  // Population size; 0 -> 4 + floor(3 ln n). Otherwise >= 2.
  int lambda = 0;
  // Initial step size, in the units of x; 0 -> 0.3 min_i (upper_i - lower_i)
  // (needs bounds). [T] advises sigma0 ~ 0.3 of the search range.
  double sigma0 = 0;
  // Box: both empty (unbounded), or both of size n, finite, lower < upper.
  std::vector<double> lower, upper;
  uint64_t seed = 1;
  // Budgets (totals over restarts). The optimiser never exceeds
  // max_evaluations: it stops when the next generation would not fit, so
  // max_evaluations must be >= lambda.
  int64_t max_evaluations = 10000;
  int64_t max_generations = std::numeric_limits<int64_t>::max();
  double target_cost = -std::numeric_limits<double>::infinity();
  // Termination criteria of [T] Appendix B. tol_fun: range of the best costs of
  // the last 10 + ceil(30 n / lambda) generations and of all costs of the
  // current one. tol_x: absolute, in (internal) units of x. 0 disables.
  double tol_fun = 1e-12;
  double tol_x = 1e-12;
  // Stop a run when its best cost has not strictly decreased for this many
  // generations; 0 disables.
  int stagnation_generations = 0;
  // Number of IPOP restarts (each doubles lambda); 0 = a single run.
  int restarts = 0;
  // Negative recombination weights in the covariance update ([T] Table 1).
  bool active_covariance = true;
  // Largest accepted condition number of C.
  double max_condition = 1e14;

  // Checks the options on their own (sizes of lower/upper, finiteness, order,
  // budgets); `why` gets a one-line reason naming the field and its value.
  bool IsValid(std::string* why) const;
  // IsValid plus the checks that need x0: dimension n >= 1, finite x0,
  // lower/upper of size n, x0 inside the box, max_evaluations >= lambda.
  bool IsValidFor(const Eigen::VectorXd& x0, std::string* why) const;
};

// The bound map T of the header comment (and its inverse on the box), per
// coordinate. Exposed for tests and for callers that want the internal view.
class CmaesBoxTransform {
 public:
  CmaesBoxTransform() = default;  // unbounded: identity
  CmaesBoxTransform(const std::vector<double>& lower, const std::vector<double>& upper);
  bool bounded() const { return !lower_.empty(); }
  // Internal (any real) -> box.
  Eigen::VectorXd ToBox(const Eigen::VectorXd& x) const;
  // Box -> internal, the preimage in [l - a, u + a]; y must lie in the box.
  Eigen::VectorXd FromBox(const Eigen::VectorXd& y) const;

 private:
  std::vector<double> lower_, upper_, margin_;
};

class Cmaes {
 public:
  // Throws InputError("invalid CMA-ES options: <why>") when
  // !options.IsValidFor(x0, &why).
  Cmaes(const Eigen::VectorXd& x0, const CmaesOptions& options);

  // The current generation's lambda candidates, each inside the box. Calling
  // Ask again before Tell returns the same candidates. Requires !Done().
  const std::vector<Eigen::VectorXd>& Ask();
  // The costs of the candidates of the last Ask, in the same order. Requires
  // a pending Ask, costs.size() == lambda(), no NaN and no -inf (TRMS_DEMAND).
  void Tell(const std::vector<double>& costs);

  bool Done() const { return stop_ != CmaesStop::kNone; }
  CmaesStop stop_reason() const { return stop_; }
  // Why each run ended (one entry per run once it has ended; restarts() + 1
  // entries once Done()).
  const std::vector<CmaesStop>& run_stop_reasons() const { return run_stops_; }

  int dimension() const { return n_; }
  const Eigen::VectorXd& best_x() const { return best_x_; }  // in the box
  double best_cost() const { return best_cost_; }           // +inf before the first Tell
  int64_t generation() const { return generation_; }        // total over runs
  int64_t evaluations() const { return evaluations_; }      // total over runs
  int restarts() const { return restarts_done_; }
  int lambda() const { return lambda_; }  // of the current run
  int mu() const { return mu_; }
  double sigma() const { return sigma_; }
  double mu_eff() const { return mu_eff_; }
  const Eigen::VectorXd& weights() const { return weights_; }  // size lambda
  // Distribution mean, mapped into the box; and in internal coordinates.
  Eigen::VectorXd mean() const { return transform_.ToBox(m_); }
  const Eigen::VectorXd& internal_mean() const { return m_; }
  const Eigen::MatrixXd& covariance() const { return C_; }  // internal coordinates
  // Condition number of C (ratio of its extreme eigenvalues).
  double condition() const;
  // Best and median cost of the last told generation (NaN before the first).
  // The median of an even-sized generation is the mean of the two middle
  // costs (+inf if either is +inf).
  double last_best_cost() const { return last_best_; }
  double last_median_cost() const { return last_median_; }

 private:
  void StartRun(int lambda);
  double Normal();
  CmaesStop LocalStop(const std::vector<double>& costs) const;

  int n_ = 0;
  CmaesOptions options_;
  CmaesBoxTransform transform_;
  Eigen::VectorXd x0_internal_;
  double sigma0_ = 0;
  std::mt19937_64 rng_;
  bool has_spare_normal_ = false;
  double spare_normal_ = 0;

  // Strategy parameters of the current run.
  int lambda_ = 0, mu_ = 0;
  Eigen::VectorXd weights_;
  double mu_eff_ = 0, c_sigma_ = 0, d_sigma_ = 0, c_c_ = 0, c_1_ = 0, c_mu_ = 0, chi_n_ = 0;

  // Distribution state (internal coordinates).
  Eigen::VectorXd m_, p_sigma_, p_c_, eig_sqrt_;
  Eigen::MatrixXd C_, B_;
  double sigma_ = 0;
  bool eigen_ok_ = true;

  // The pending generation.
  bool pending_ = false;
  Eigen::MatrixXd z_;         // n x lambda standard normal samples
  Eigen::MatrixXd x_internal_;  // n x lambda
  std::vector<Eigen::VectorXd> candidates_;

  // Bookkeeping.
  int64_t generation_ = 0, evaluations_ = 0, run_generation_ = 0;
  int restarts_done_ = 0;
  Eigen::VectorXd best_x_;
  double best_cost_ = std::numeric_limits<double>::infinity();
  double run_best_cost_ = std::numeric_limits<double>::infinity();
  int64_t run_best_generation_ = 0;
  std::deque<double> recent_bests_;  // for tol_fun
  double last_best_ = std::numeric_limits<double>::quiet_NaN();
  double last_median_ = std::numeric_limits<double>::quiet_NaN();
  CmaesStop stop_ = CmaesStop::kNone;
  std::vector<CmaesStop> run_stops_;
};

// The objective as the evaluators see it: the candidate and its index in the
// generation (which a caller may use, e.g. to pick a per-candidate workspace).
using CmaesObjective = std::function<double(const Eigen::VectorXd& x, size_t index)>;

// Evaluates f on every xs[i] by ParallelFor (parallel.h: `threads` threads,
// <= 0: all cores, never more threads than points) and returns the costs by
// index, so the result does not depend on the thread count or scheduling. f
// must be safe to call concurrently. If some calls throw, no further point is
// started and, after all threads have joined, the exception of the lowest
// index is rethrown (ParallelFor's semantics).
std::vector<double> EvaluateParallel(const std::vector<Eigen::VectorXd>& xs,
                                     const CmaesObjective& f, int threads);

struct CmaesGenerationRecord {
  int64_t generation = 0;   // 1-based, total over runs
  int64_t evaluations = 0;  // after this generation
  int run = 0;              // 0 for the first run, k after k restarts
  double best_cost = 0;     // of this generation
  double median_cost = 0;   // of this generation
  double best_so_far = 0;   // over all generations so far
  double sigma = 0;         // after the update
};

struct CmaesResult {
  Eigen::VectorXd best_x;
  double best_cost = std::numeric_limits<double>::infinity();
  CmaesStop stop = CmaesStop::kNone;
  std::vector<CmaesStop> run_stop_reasons;
  int64_t evaluations = 0;
  int64_t generations = 0;
  int restarts = 0;
  std::vector<CmaesGenerationRecord> history;
};

// Ask / EvaluateParallel / Tell until Done(). Throws InputError on invalid
// options (see Cmaes), and whatever f throws.
CmaesResult MinimizeCmaes(const CmaesObjective& f, const Eigen::VectorXd& x0,
                          const CmaesOptions& options, int threads = 1);

}  // namespace trms
