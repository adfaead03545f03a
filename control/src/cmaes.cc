#include "trms/cmaes.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "trms/errors.h"
#include "trms/parallel.h"
#include "trms/symmetric_eigen.h"

namespace trms {

namespace {

constexpr double kPi = 3.14159265358979323846;
// Width of the quadratic bound margin as a share of the box width (header).
constexpr double kMarginShare = 1.0 / 20.0;
constexpr double kTolUpSigma = 1e20;

int DefaultLambda(int n) { return 4 + static_cast<int>(std::floor(3.0 * std::log(n))); }

std::string Num(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

}  // namespace

const char* CmaesStopName(CmaesStop s) {
  switch (s) {
    case CmaesStop::kNone: return "none";
    case CmaesStop::kMaxEvaluations: return "max_evaluations";
    case CmaesStop::kMaxGenerations: return "max_generations";
    case CmaesStop::kTargetCost: return "target_cost";
    case CmaesStop::kTolFun: return "tol_fun";
    case CmaesStop::kTolX: return "tol_x";
    case CmaesStop::kStagnation: return "stagnation";
    case CmaesStop::kConditionCov: return "condition_cov";
    case CmaesStop::kNoEffect: return "no_effect";
    case CmaesStop::kTolUpSigma: return "tol_up_sigma";
  }
  return "unknown";
}

bool IsLocalCmaesStop(CmaesStop s) {
  switch (s) {
    case CmaesStop::kTolFun:
    case CmaesStop::kTolX:
    case CmaesStop::kStagnation:
    case CmaesStop::kConditionCov:
    case CmaesStop::kNoEffect:
    case CmaesStop::kTolUpSigma: return true;
    default: return false;
  }
}

// ---------------------------------------------------------------------------
// Options

bool CmaesOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (lambda != 0 && lambda < 2)
    return fail("lambda = " + std::to_string(lambda) + ": must be 0 (default) or >= 2");
  if (!(std::isfinite(sigma0) && sigma0 >= 0))
    return fail("sigma0 = " + Num(sigma0) + ": must be finite and > 0 (or 0 for 0.3 of the box)");
  if (lower.size() != upper.size())
    return fail("lower has " + std::to_string(lower.size()) + " entries but upper has " +
                std::to_string(upper.size()) + ": give both (same size) or neither");
  for (size_t i = 0; i < lower.size(); ++i) {
    if (!std::isfinite(lower[i]) || !std::isfinite(upper[i]))
      return fail("bounds of coordinate " + std::to_string(i) + " = [" + Num(lower[i]) + ", " +
                  Num(upper[i]) + "]: must be finite");
    if (!(lower[i] < upper[i]))
      return fail("bounds of coordinate " + std::to_string(i) + " = [" + Num(lower[i]) + ", " +
                  Num(upper[i]) + "]: need lower < upper");
  }
  if (sigma0 == 0 && lower.empty())
    return fail("sigma0 = 0 (0.3 of the box) needs bounds; give sigma0 > 0 for an unbounded search");
  if (max_evaluations < 1)
    return fail("max_evaluations = " + std::to_string(max_evaluations) + ": must be >= 1");
  if (max_generations < 1)
    return fail("max_generations = " + std::to_string(max_generations) + ": must be >= 1");
  if (std::isnan(target_cost)) return fail("target_cost is NaN");
  if (!(tol_fun >= 0)) return fail("tol_fun = " + Num(tol_fun) + ": must be >= 0");
  if (!(tol_x >= 0)) return fail("tol_x = " + Num(tol_x) + ": must be >= 0");
  if (stagnation_generations < 0)
    return fail("stagnation_generations = " + std::to_string(stagnation_generations) +
                ": must be >= 0 (0 disables)");
  if (restarts < 0) return fail("restarts = " + std::to_string(restarts) + ": must be >= 0");
  if (!(max_condition > 1))
    return fail("max_condition = " + Num(max_condition) + ": must be > 1");
  return true;
}

bool CmaesOptions::IsValidFor(const Eigen::VectorXd& x0, std::string* why) const {
  if (!IsValid(why)) return false;
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  const int n = static_cast<int>(x0.size());
  if (n < 1) return fail("x0 is empty: the search needs at least one dimension");
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(x0[i]))
      return fail("x0[" + std::to_string(i) + "] = " + Num(x0[i]) + ": must be finite");
  if (!lower.empty()) {
    if (static_cast<int>(lower.size()) != n)
      return fail("x0 has " + std::to_string(n) + " entries but lower/upper have " +
                  std::to_string(lower.size()));
    for (int i = 0; i < n; ++i)
      if (!(x0[i] >= lower[i] && x0[i] <= upper[i]))
        return fail("x0[" + std::to_string(i) + "] = " + Num(x0[i]) + " is outside its bounds [" +
                    Num(lower[i]) + ", " + Num(upper[i]) + "]");
  }
  const int lam = lambda > 0 ? lambda : DefaultLambda(n);
  if (max_evaluations < lam)
    return fail("max_evaluations = " + std::to_string(max_evaluations) +
                " is below one generation (lambda = " + std::to_string(lam) + ")");
  return true;
}

// ---------------------------------------------------------------------------
// Bound transform

CmaesBoxTransform::CmaesBoxTransform(const std::vector<double>& lower,
                                     const std::vector<double>& upper)
    : lower_(lower), upper_(upper), margin_(lower.size()) {
  TRMS_DEMAND(lower.size() == upper.size());
  for (size_t i = 0; i < lower.size(); ++i) {
    TRMS_DEMAND(lower[i] < upper[i]);
    margin_[i] = kMarginShare * (upper[i] - lower[i]);
  }
}

Eigen::VectorXd CmaesBoxTransform::ToBox(const Eigen::VectorXd& x) const {
  if (!bounded()) return x;
  TRMS_DEMAND(static_cast<size_t>(x.size()) == lower_.size());
  Eigen::VectorXd y(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double l = lower_[i], u = upper_[i], a = margin_[i];
    const double lo = l - a, len = u - l + 2 * a;
    // Fold x into [lo, lo + len] by the mirror symmetries at lo and lo + len.
    double s = std::fmod(x[i] - lo, 2 * len);
    if (s < 0) s += 2 * len;
    if (s > len) s = 2 * len - s;
    const double xf = lo + s;
    double v;
    if (xf < l + a) {
      v = l + (xf - lo) * (xf - lo) / (4 * a);
    } else if (xf > u - a) {
      v = u - (u + a - xf) * (u + a - xf) / (4 * a);
    } else {
      v = xf;
    }
    y[i] = std::min(u, std::max(l, v));  // rounding only
  }
  return y;
}

Eigen::VectorXd CmaesBoxTransform::FromBox(const Eigen::VectorXd& y) const {
  if (!bounded()) return y;
  TRMS_DEMAND(static_cast<size_t>(y.size()) == lower_.size());
  Eigen::VectorXd x(y.size());
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    const double l = lower_[i], u = upper_[i], a = margin_[i];
    TRMS_DEMAND(y[i] >= l && y[i] <= u);
    if (y[i] < l + a) {
      x[i] = l - a + std::sqrt(4 * a * (y[i] - l));
    } else if (y[i] > u - a) {
      x[i] = u + a - std::sqrt(4 * a * (u - y[i]));
    } else {
      x[i] = y[i];
    }
  }
  return x;
}

// ---------------------------------------------------------------------------
// Cmaes

Cmaes::Cmaes(const Eigen::VectorXd& x0, const CmaesOptions& options) : options_(options) {
  std::string why;
  if (!options.IsValidFor(x0, &why)) throw InputError("invalid CMA-ES options: " + why);
  n_ = static_cast<int>(x0.size());
  if (!options.lower.empty()) transform_ = CmaesBoxTransform(options.lower, options.upper);
  x0_internal_ = transform_.FromBox(x0);
  if (options.sigma0 > 0) {
    sigma0_ = options.sigma0;
  } else {
    double width = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n_; ++i) width = std::min(width, options.upper[i] - options.lower[i]);
    sigma0_ = 0.3 * width;
  }
  rng_.seed(options.seed);
  best_x_ = x0;
  StartRun(options.lambda > 0 ? options.lambda : DefaultLambda(n_));
}

void Cmaes::StartRun(int lambda) {
  const double n = n_;
  lambda_ = lambda;
  mu_ = lambda / 2;

  // [T] Table 1.
  Eigen::VectorXd wp(lambda_);
  for (int i = 0; i < lambda_; ++i) wp[i] = std::log((lambda_ + 1) / 2.0) - std::log(i + 1.0);
  const Eigen::VectorXd wpos = wp.head(mu_);
  mu_eff_ = wpos.sum() * wpos.sum() / wpos.squaredNorm();
  c_sigma_ = (mu_eff_ + 2) / (n + mu_eff_ + 5);
  d_sigma_ = 1 + 2 * std::max(0.0, std::sqrt((mu_eff_ - 1) / (n + 1)) - 1) + c_sigma_;
  c_c_ = (4 + mu_eff_ / n) / (n + 4 + 2 * mu_eff_ / n);
  const double alpha_cov = 2;
  c_1_ = alpha_cov / ((n + 1.3) * (n + 1.3) + mu_eff_);
  c_mu_ = std::min(1 - c_1_, alpha_cov * (0.25 + mu_eff_ + 1 / mu_eff_ - 2) /
                                 ((n + 2) * (n + 2) + alpha_cov * mu_eff_ / 2));
  chi_n_ = std::sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n));

  weights_ = Eigen::VectorXd::Zero(lambda_);
  double sum_pos = 0, sum_neg = 0;  // sum_neg of |w'| over w' < 0
  for (int i = 0; i < lambda_; ++i) (wp[i] >= 0 ? sum_pos : sum_neg) += std::abs(wp[i]);
  for (int i = 0; i < lambda_; ++i) {
    if (wp[i] >= 0) weights_[i] = wp[i] / sum_pos;
  }
  if (options_.active_covariance && sum_neg > 0) {
    const Eigen::VectorXd wneg = wp.tail(lambda_ - mu_);
    const double mu_eff_neg = wneg.sum() * wneg.sum() / wneg.squaredNorm();
    const double alpha_mu = 1 + c_1_ / c_mu_;
    const double alpha_mu_eff = 1 + 2 * mu_eff_neg / (mu_eff_ + 2);
    const double alpha_posdef = (1 - c_1_ - c_mu_) / (n * c_mu_);
    const double scale = std::min({alpha_mu, alpha_mu_eff, alpha_posdef}) / sum_neg;
    for (int i = 0; i < lambda_; ++i)
      if (wp[i] < 0) weights_[i] = scale * wp[i];
  }

  m_ = x0_internal_;
  sigma_ = sigma0_;
  p_sigma_ = Eigen::VectorXd::Zero(n_);
  p_c_ = Eigen::VectorXd::Zero(n_);
  C_ = Eigen::MatrixXd::Identity(n_, n_);
  B_ = Eigen::MatrixXd::Identity(n_, n_);
  eig_sqrt_ = Eigen::VectorXd::Ones(n_);
  eigen_ok_ = true;
  run_generation_ = 0;
  run_best_cost_ = std::numeric_limits<double>::infinity();
  run_best_generation_ = 0;
  recent_bests_.clear();
  pending_ = false;
  z_.resize(n_, lambda_);
  x_internal_.resize(n_, lambda_);
  candidates_.assign(lambda_, Eigen::VectorXd(n_));
}

double Cmaes::Normal() {
  if (has_spare_normal_) {
    has_spare_normal_ = false;
    return spare_normal_;
  }
  // Box-Muller on two 53-bit uniforms; u1 in (0, 1] keeps the log finite.
  const double u1 = (static_cast<double>(rng_() >> 11) + 1.0) * 0x1.0p-53;
  const double u2 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_normal_ = r * std::sin(2 * kPi * u2);
  has_spare_normal_ = true;
  return r * std::cos(2 * kPi * u2);
}

const std::vector<Eigen::VectorXd>& Cmaes::Ask() {
  TRMS_DEMAND_MSG(!Done(), "Cmaes::Ask after the optimisation ended");
  if (!pending_) {
    for (int k = 0; k < lambda_; ++k) {
      for (int i = 0; i < n_; ++i) z_(i, k) = Normal();
      x_internal_.col(k) = m_ + sigma_ * (B_ * eig_sqrt_.cwiseProduct(z_.col(k)));
      candidates_[k] = transform_.ToBox(x_internal_.col(k));
    }
    pending_ = true;
  }
  return candidates_;
}

void Cmaes::Tell(const std::vector<double>& costs) {
  TRMS_DEMAND_MSG(pending_, "Cmaes::Tell without a pending Ask");
  TRMS_DEMAND_MSG(static_cast<int>(costs.size()) == lambda_,
                  "Cmaes::Tell got " + std::to_string(costs.size()) + " costs for " +
                      std::to_string(lambda_) + " candidates");
  for (size_t k = 0; k < costs.size(); ++k) {
    TRMS_DEMAND_MSG(!std::isnan(costs[k]) && costs[k] > -std::numeric_limits<double>::infinity(),
                    "Cmaes::Tell: cost of candidate " + std::to_string(k) + " is " +
                        Num(costs[k]) + " (NaN and -inf are not costs)");
  }
  pending_ = false;
  evaluations_ += lambda_;
  ++generation_;
  ++run_generation_;

  // Rank; ties keep the candidate order, so the ranking is deterministic.
  std::vector<int> order(lambda_);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return costs[a] < costs[b]; });

  const double gen_best = costs[order[0]];
  if (gen_best < best_cost_) {
    best_cost_ = gen_best;
    best_x_ = candidates_[order[0]];
  }
  if (gen_best < run_best_cost_) {
    run_best_cost_ = gen_best;
    run_best_generation_ = run_generation_;
  }
  last_best_ = gen_best;
  if (lambda_ % 2 == 1) {
    last_median_ = costs[order[lambda_ / 2]];
  } else {
    const double a = costs[order[lambda_ / 2 - 1]], b = costs[order[lambda_ / 2]];
    last_median_ = std::isinf(b) ? b : 0.5 * (a + b);
  }
  recent_bests_.push_back(gen_best);
  const size_t history = 10 + static_cast<size_t>(std::ceil(30.0 * n_ / lambda_));
  while (recent_bests_.size() > history) recent_bests_.pop_front();

  // Recombination, from z (y_k = B D z_k exactly, free of the rounding of
  // (x_k - m) / sigma).
  Eigen::VectorXd z_w = Eigen::VectorXd::Zero(n_);
  for (int i = 0; i < mu_; ++i) z_w += weights_[i] * z_.col(order[i]);
  const Eigen::VectorXd y_w = B_ * eig_sqrt_.cwiseProduct(z_w);
  m_ += sigma_ * y_w;  // c_m = 1

  // Step-size path; C^{-1/2} y_w = B D^-1 B' B D z_w = B z_w.
  p_sigma_ = (1 - c_sigma_) * p_sigma_ + std::sqrt(c_sigma_ * (2 - c_sigma_) * mu_eff_) * (B_ * z_w);
  const double ps_norm = p_sigma_.norm();
  const double ps_bias = std::sqrt(1 - std::pow(1 - c_sigma_, 2.0 * run_generation_));
  const bool h_sigma = ps_norm / ps_bias < (1.4 + 2.0 / (n_ + 1)) * chi_n_;
  p_c_ = (1 - c_c_) * p_c_;
  if (h_sigma) p_c_ += std::sqrt(c_c_ * (2 - c_c_) * mu_eff_) * y_w;
  const double delta_h = h_sigma ? 0.0 : c_c_ * (2 - c_c_);

  // Covariance: rank-one + rank-mu (with negative weights rescaled by
  // n / |C^{-1/2} y|^2 = n / |z|^2).
  Eigen::MatrixXd rank_mu = Eigen::MatrixXd::Zero(n_, n_);
  for (int i = 0; i < lambda_; ++i) {
    double w = weights_[i];
    if (w == 0) continue;
    const Eigen::VectorXd z = z_.col(order[i]);
    if (w < 0) w *= n_ / std::max(z.squaredNorm(), 1e-300);
    const Eigen::VectorXd y = B_ * eig_sqrt_.cwiseProduct(z);
    rank_mu.noalias() += w * y * y.transpose();
  }
  C_ = (1 + c_1_ * delta_h - c_1_ - c_mu_ * weights_.sum()) * C_ +
       c_1_ * p_c_ * p_c_.transpose() + c_mu_ * rank_mu;
  C_ = 0.5 * (C_ + C_.transpose()).eval();

  // CSA. The exponent is capped at 1 (a safeguard against a blow-up in the
  // first generations; it is not in [T] and does not act in normal runs).
  sigma_ *= std::exp(std::min(1.0, (c_sigma_ / d_sigma_) * (ps_norm / chi_n_ - 1)));

  const SymmetricEigen es = SymmetricEigenDecomposition(C_);
  eigen_ok_ = es.ok && es.values.minCoeff() > 0 &&
              es.values.maxCoeff() <= options_.max_condition * es.values.minCoeff();
  if (es.ok && es.values.minCoeff() > 0) {
    B_ = es.vectors;
    eig_sqrt_ = es.values.cwiseSqrt();
  }

  // Termination.
  CmaesStop stop = CmaesStop::kNone;
  if (best_cost_ <= options_.target_cost) {
    stop = CmaesStop::kTargetCost;
  } else {
    stop = LocalStop(costs);
  }
  if (stop == CmaesStop::kNone) {
    if (generation_ >= options_.max_generations) {
      stop = CmaesStop::kMaxGenerations;
    } else if (evaluations_ + lambda_ > options_.max_evaluations) {
      stop = CmaesStop::kMaxEvaluations;
    }
  }
  if (stop == CmaesStop::kNone) return;
  run_stops_.push_back(stop);
  if (IsLocalCmaesStop(stop) && restarts_done_ < options_.restarts &&
      generation_ < options_.max_generations &&
      evaluations_ + 2 * static_cast<int64_t>(lambda_) <= options_.max_evaluations) {
    ++restarts_done_;
    StartRun(2 * lambda_);
    return;
  }
  stop_ = stop;
}

CmaesStop Cmaes::LocalStop(const std::vector<double>& costs) const {
  if (!eigen_ok_) return CmaesStop::kConditionCov;
  if (!std::isfinite(sigma_) || sigma_ > kTolUpSigma * sigma0_) return CmaesStop::kTolUpSigma;
  if (options_.tol_fun > 0 &&
      recent_bests_.size() == 10 + static_cast<size_t>(std::ceil(30.0 * n_ / lambda_))) {
    double lo = *std::min_element(recent_bests_.begin(), recent_bests_.end());
    double hi = *std::max_element(recent_bests_.begin(), recent_bests_.end());
    lo = std::min(lo, *std::min_element(costs.begin(), costs.end()));
    hi = std::max(hi, *std::max_element(costs.begin(), costs.end()));
    if (std::isfinite(hi) && hi - lo < options_.tol_fun) return CmaesStop::kTolFun;
  }
  if (options_.tol_x > 0) {
    bool small = true;
    for (int i = 0; i < n_ && small; ++i)
      small = sigma_ * std::max(std::sqrt(C_(i, i)), std::abs(p_c_[i])) < options_.tol_x;
    if (small) return CmaesStop::kTolX;
  }
  {
    // [T] Appendix B: NoEffectAxis (one principal axis per generation) and
    // NoEffectCoord.
    const int axis = static_cast<int>(run_generation_ % n_);
    const Eigen::VectorXd shifted = m_ + 0.1 * sigma_ * eig_sqrt_[axis] * B_.col(axis);
    if ((shifted.array() == m_.array()).all()) return CmaesStop::kNoEffect;
    for (int i = 0; i < n_; ++i)
      if (m_[i] + 0.2 * sigma_ * std::sqrt(C_(i, i)) == m_[i]) return CmaesStop::kNoEffect;
  }
  if (options_.stagnation_generations > 0 &&
      run_generation_ - run_best_generation_ >= options_.stagnation_generations)
    return CmaesStop::kStagnation;
  return CmaesStop::kNone;
}

double Cmaes::condition() const {
  const double lo = eig_sqrt_.minCoeff(), hi = eig_sqrt_.maxCoeff();
  return (hi * hi) / (lo * lo);
}

// ---------------------------------------------------------------------------
// Evaluation helpers

std::vector<double> EvaluateParallel(const std::vector<Eigen::VectorXd>& xs,
                                     const CmaesObjective& f, int threads) {
  std::vector<double> costs(xs.size(), std::numeric_limits<double>::quiet_NaN());
  ParallelFor(xs.size(), threads, [&](size_t i) { costs[i] = f(xs[i], i); });
  return costs;
}

CmaesResult MinimizeCmaes(const CmaesObjective& f, const Eigen::VectorXd& x0,
                          const CmaesOptions& options, int threads) {
  Cmaes es(x0, options);
  CmaesResult result;
  while (!es.Done()) {
    const int run = es.restarts();
    const std::vector<double> costs = EvaluateParallel(es.Ask(), f, threads);
    es.Tell(costs);
    CmaesGenerationRecord r;
    r.generation = es.generation();
    r.evaluations = es.evaluations();
    r.run = run;
    r.best_cost = es.last_best_cost();
    r.median_cost = es.last_median_cost();
    r.best_so_far = es.best_cost();
    r.sigma = es.sigma();
    result.history.push_back(r);
  }
  result.best_x = es.best_x();
  result.best_cost = es.best_cost();
  result.stop = es.stop_reason();
  result.run_stop_reasons = es.run_stop_reasons();
  result.evaluations = es.evaluations();
  result.generations = es.generation();
  result.restarts = es.restarts();
  return result;
}

}  // namespace trms
