// Tests of the ask/tell CMA-ES (control/include/trms/cmaes.h).
//
// Budgets and tolerances below were measured on this implementation before
// they were written down (10-D, bounds [-5, 5]^10, x0 and sigma0 as in each
// test; seeds 1..N):
//   sphere,     x0 = 3, sigma0 = 2, target 1e-8: 200/200 seeds, 1320..1750 evaluations;
//   Rosenbrock, x0 = 0, sigma0 = 0.5, target 1e-6, one run: 197/200 seeds reach it in
//     3760..6220 evaluations; the other 3 converge to the known local minimum
//     f = 3.98658 near (-1, 1, ..., 1) (seed 77 among them);
//   Rosenbrock with 5 IPOP restarts: 300/300 seeds, at most 12570 evaluations;
//   shifted sphere with its minimiser outside the box: 100/100 seeds end on the
//     box corner to 1.8e-15, at most 2910 evaluations.
#include <cmath>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "trms/cmaes.h"
#include "trms/errors.h"
#include "trms/parallel.h"

namespace trms {
namespace cmaes_test {
namespace {

constexpr int kN = 10;

double Sphere(const Eigen::VectorXd& x, size_t) { return x.squaredNorm(); }

double Rosenbrock(const Eigen::VectorXd& x, size_t) {
  double s = 0;
  for (Eigen::Index i = 0; i + 1 < x.size(); ++i) {
    const double a = x[i + 1] - x[i] * x[i], b = 1 - x[i];
    s += 100 * a * a + b * b;
  }
  return s;
}

CmaesOptions BoxOptions(double lo = -5, double hi = 5) {
  CmaesOptions o;
  o.lower.assign(kN, lo);
  o.upper.assign(kN, hi);
  return o;
}

// --- strategy parameters ----------------------------------------------------

TEST(CmaesTest, DefaultStrategyParametersMatchTable1) {
  // Expected values computed independently from the formulas of Hansen's
  // tutorial, Table 1 (Python, double precision). pycma prints the same
  // "(5_w,10)-aCMA-ES (mu_w=3.2,w_1=46%)" for n = 10.
  CmaesOptions o = BoxOptions();
  Cmaes es(Eigen::VectorXd::Zero(kN), o);
  EXPECT_EQ(es.lambda(), 10);
  EXPECT_EQ(es.mu(), 5);
  EXPECT_NEAR(es.mu_eff(), 3.1672992814107026, 1e-14);
  const double expected[10] = {0.45627264690340597,  0.2707530970017852,   0.16223111715866978,
                               0.08523354710016448,  0.025509591835974777, -0.08001260758087221,
                               -0.22176416099914645, -0.3445549417848209,  -0.45286408637842174,
                               -0.5497499176973852};
  ASSERT_EQ(es.weights().size(), 10);
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(es.weights()[i], expected[i], 1e-14) << i;
  EXPECT_NEAR(es.weights().head(5).sum(), 1.0, 1e-15);
  // sigma0 = 0 -> 0.3 of the box width.
  EXPECT_DOUBLE_EQ(es.sigma(), 3.0);

  // n = 2: lambda = 6, mu = 3, mu_eff = 2.0286 (Table 1).
  CmaesOptions o2;
  o2.sigma0 = 1;
  Cmaes es2(Eigen::VectorXd::Zero(2), o2);
  EXPECT_EQ(es2.lambda(), 6);
  EXPECT_EQ(es2.mu(), 3);
  EXPECT_NEAR(es2.mu_eff(), 2.0286114646100617, 1e-14);
  EXPECT_NEAR(es2.weights()[5], -1.1559817781589212, 1e-14);

  // Passive (classic) weights: zero beyond mu.
  o.active_covariance = false;
  Cmaes passive(Eigen::VectorXd::Zero(kN), o);
  for (int i = 5; i < 10; ++i) EXPECT_EQ(passive.weights()[i], 0.0);
  EXPECT_NEAR(passive.weights()[0], expected[0], 1e-14);
}

// --- bound transform ---------------------------------------------------------

TEST(CmaesTest, BoxTransformIsIdentityInsideAndFoldsEverythingIntoTheBox) {
  const std::vector<double> lo = {-5, 0, 10}, hi = {5, 1, 10.5};
  CmaesBoxTransform T(lo, hi);
  // Identity on [l + a, u - a] (a = width / 20).
  Eigen::VectorXd inner(3);
  inner << 4.4, 0.06, 10.474;
  EXPECT_EQ(T.ToBox(inner), inner);
  // Inside the box, FromBox is the inverse of ToBox.
  for (double s : {0.0, 1e-12, 0.01, 0.3, 0.5, 0.77, 0.99, 1.0}) {
    Eigen::VectorXd y(3);
    for (int i = 0; i < 3; ++i) y[i] = lo[i] + s * (hi[i] - lo[i]);
    const Eigen::VectorXd back = T.ToBox(T.FromBox(y));
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(back[i], y[i], 1e-12 * (1 + std::abs(y[i]))) << s;
  }
  // Any internal point lands in the box; mirror symmetry about l - a;
  // periodicity 2 (u - l + 2a); continuity at the seams.
  for (double x = -40; x <= 40; x += 0.37) {
    Eigen::VectorXd v = Eigen::VectorXd::Constant(3, x);
    const Eigen::VectorXd y = T.ToBox(v);
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(y[i], lo[i]);
      EXPECT_LE(y[i], hi[i]);
    }
  }
  const double a = 0.5, l = -5, u = 5, period = 2 * (u - l + 2 * a);
  for (double d : {0.1, 0.7, 3.0, 9.0}) {
    Eigen::VectorXd p(3), q(3), r(3);
    p << l - a + d, 0.5, 10.25;
    q << l - a - d, 0.5, 10.25;
    r << l - a + d + period, 0.5, 10.25;
    EXPECT_NEAR(T.ToBox(p)[0], T.ToBox(q)[0], 1e-12);
    EXPECT_NEAR(T.ToBox(p)[0], T.ToBox(r)[0], 1e-12);
  }
  Eigen::VectorXd seam(3);
  seam << l + a, 0.5, 10.25;  // quadratic piece meets identity: value and slope match
  const double eps = 1e-7;
  Eigen::VectorXd left = seam, right = seam;
  left[0] -= eps;
  right[0] += eps;
  EXPECT_NEAR(T.ToBox(left)[0], l + a - eps, 1e-13);
  EXPECT_NEAR(T.ToBox(right)[0], l + a + eps, 1e-13);
  // The bound itself is reached at the interior point l - a.
  Eigen::VectorXd at(3);
  at << l - a, -0.05, 10.525;
  EXPECT_EQ(T.ToBox(at)[0], l);
  EXPECT_EQ(T.ToBox(at)[1], 0.0);
  EXPECT_EQ(T.ToBox(at)[2], 10.5);
}

TEST(CmaesTest, CandidatesStayInTheBoxEvenWithAHugeStepSize) {
  CmaesOptions o = BoxOptions(-1, 1);
  o.sigma0 = 100;
  Cmaes es(Eigen::VectorXd::Constant(kN, 0.9), o);
  for (int g = 0; g < 20 && !es.Done(); ++g) {
    const auto& xs = es.Ask();
    std::vector<double> costs;
    for (const auto& x : xs) {
      EXPECT_LE(x.maxCoeff(), 1.0);
      EXPECT_GE(x.minCoeff(), -1.0);
      costs.push_back(Sphere(x, 0));
    }
    es.Tell(costs);
  }
}

// --- convergence -------------------------------------------------------------

TEST(CmaesTest, SphereReachesOneEMinus8Within5000Evaluations) {
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    CmaesOptions o = BoxOptions();
    o.sigma0 = 2;
    o.seed = seed;
    o.max_evaluations = 5000;
    o.target_cost = 1e-8;
    const CmaesResult r = MinimizeCmaes(Sphere, Eigen::VectorXd::Constant(kN, 3.0), o);
    EXPECT_EQ(r.stop, CmaesStop::kTargetCost) << "seed " << seed << ": " << CmaesStopName(r.stop);
    EXPECT_LE(r.best_cost, 1e-8) << seed;
    EXPECT_LE(r.evaluations, 5000) << seed;
    EXPECT_LT(r.best_x.cwiseAbs().maxCoeff(), 1e-4) << seed;
    EXPECT_DOUBLE_EQ(r.best_cost, r.best_x.squaredNorm());
  }
}

TEST(CmaesTest, SphereWithoutTargetEndsOnALocalCriterionNearZero) {
  CmaesOptions o = BoxOptions();
  o.sigma0 = 2;
  o.seed = 3;
  const CmaesResult r = MinimizeCmaes(Sphere, Eigen::VectorXd::Constant(kN, 3.0), o);
  EXPECT_TRUE(IsLocalCmaesStop(r.stop)) << CmaesStopName(r.stop);
  EXPECT_LT(r.best_cost, 1e-11);
  EXPECT_LT(r.evaluations, o.max_evaluations);
  ASSERT_EQ(r.run_stop_reasons.size(), 1u);
  EXPECT_EQ(r.run_stop_reasons[0], r.stop);
}

TEST(CmaesTest, UnboundedSphereConverges) {
  CmaesOptions o;
  o.sigma0 = 1;
  o.seed = 5;
  o.target_cost = 1e-10;
  const CmaesResult r = MinimizeCmaes(Sphere, Eigen::VectorXd::Constant(kN, 10.0), o);
  EXPECT_EQ(r.stop, CmaesStop::kTargetCost);
  EXPECT_LE(r.evaluations, 5000);
}

TEST(CmaesTest, RosenbrockReachesOneEMinus6Within10000Evaluations) {
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    CmaesOptions o = BoxOptions();
    o.sigma0 = 0.5;
    o.seed = seed;
    o.max_evaluations = 10000;
    o.target_cost = 1e-6;
    const CmaesResult r = MinimizeCmaes(Rosenbrock, Eigen::VectorXd::Zero(kN), o);
    EXPECT_EQ(r.stop, CmaesStop::kTargetCost) << seed << ": " << CmaesStopName(r.stop);
    EXPECT_LE(r.best_cost, 1e-6) << seed;
    EXPECT_LT((r.best_x.array() - 1).abs().maxCoeff(), 1e-2) << seed;
  }
}

TEST(CmaesTest, IpopRestartEscapesTheRosenbrockLocalMinimum) {
  CmaesOptions o = BoxOptions();
  o.sigma0 = 0.5;
  o.seed = 77;  // one run ends in the local minimum (header comment)
  o.max_evaluations = 20000;
  o.target_cost = 1e-6;
  const CmaesResult single = MinimizeCmaes(Rosenbrock, Eigen::VectorXd::Zero(kN), o);
  EXPECT_TRUE(IsLocalCmaesStop(single.stop)) << CmaesStopName(single.stop);
  EXPECT_NEAR(single.best_cost, 3.98658, 1e-4);
  EXPECT_LT(single.best_x[0], -0.9);

  o.restarts = 5;
  Cmaes es(Eigen::VectorXd::Zero(kN), o);
  while (!es.Done()) {
    const auto& xs = es.Ask();
    std::vector<double> c;
    for (const auto& x : xs) c.push_back(Rosenbrock(x, 0));
    es.Tell(c);
  }
  EXPECT_EQ(es.stop_reason(), CmaesStop::kTargetCost);
  EXPECT_LE(es.best_cost(), 1e-6);
  EXPECT_GE(es.restarts(), 1);
  EXPECT_EQ(es.lambda(), 10 << es.restarts());  // IPOP doubles lambda
  EXPECT_EQ(es.run_stop_reasons().size(), static_cast<size_t>(es.restarts()) + 1);
  EXPECT_LE(es.evaluations(), 20000);

  // IPOP over more seeds, all within the 20000 budget (measured max 12570).
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    o.seed = seed;
    const CmaesResult r = MinimizeCmaes(Rosenbrock, Eigen::VectorXd::Zero(kN), o);
    EXPECT_LE(r.best_cost, 1e-6) << seed;
  }
}

double ShiftedSphere(const Eigen::VectorXd& x, size_t) {
  // Minimiser (-7, 7, -7, ...) outside [-5, 5]^10: the constrained optimum is
  // the corner (-5, 5, -5, ...) with cost 10 * 2^2 = 40.
  double s = 0;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double d = x[i] - (i % 2 ? 7.0 : -7.0);
    s += d * d;
  }
  return s;
}

TEST(CmaesTest, OptimumOutsideTheBoxConvergesToTheCorner) {
  Eigen::VectorXd corner(kN);
  for (int i = 0; i < kN; ++i) corner[i] = i % 2 ? 5.0 : -5.0;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    CmaesOptions o = BoxOptions();
    o.sigma0 = 2;
    o.seed = seed;
    o.max_evaluations = 5000;
    const CmaesResult r = MinimizeCmaes(ShiftedSphere, Eigen::VectorXd::Zero(kN), o);
    EXPECT_TRUE(IsLocalCmaesStop(r.stop)) << CmaesStopName(r.stop);
    EXPECT_LT((r.best_x - corner).cwiseAbs().maxCoeff(), 1e-9) << seed;
    EXPECT_NEAR(r.best_cost, 40.0, 1e-8) << seed;
  }
}

TEST(CmaesTest, InteriorOptimumInsideTheBoundMarginIsFoundExactly) {
  // 4.8 lies in the quadratic margin [4.5, 5] of the bound map.
  auto f = [](const Eigen::VectorXd& x, size_t) { return (x.array() - 4.8).square().sum(); };
  CmaesOptions o = BoxOptions();
  o.sigma0 = 2;
  o.seed = 9;
  const CmaesResult r = MinimizeCmaes(f, Eigen::VectorXd::Zero(kN), o);
  EXPECT_LT((r.best_x.array() - 4.8).abs().maxCoeff(), 1e-6);
}

TEST(CmaesTest, InfiniteAndHugeCostsRankLast) {
  // Half of the box is "failed runs": +inf for x_0 > 1, 1e12 + distance for
  // x_1 > 1 (a ranked penalty). The optimum at 0 is still found.
  auto f = [](const Eigen::VectorXd& x, size_t) {
    if (x[0] > 1) return std::numeric_limits<double>::infinity();
    if (x[1] > 1) return 1e12 + x.squaredNorm();
    return x.squaredNorm();
  };
  CmaesOptions o = BoxOptions();
  o.sigma0 = 2;
  o.seed = 4;
  o.target_cost = 1e-8;
  const CmaesResult r = MinimizeCmaes(f, Eigen::VectorXd::Constant(kN, -3.0), o);
  EXPECT_EQ(r.stop, CmaesStop::kTargetCost);
  EXPECT_LE(r.evaluations, 5000);
  for (const auto& g : r.history) EXPECT_FALSE(std::isnan(g.median_cost));
}

// --- stopping ----------------------------------------------------------------

TEST(CmaesTest, BudgetsAreNeverExceeded) {
  CmaesOptions o = BoxOptions();
  o.sigma0 = 1;
  o.max_evaluations = 105;  // lambda = 10: ten generations fit, the 11th would not
  Cmaes es(Eigen::VectorXd::Zero(kN), o);
  while (!es.Done()) {
    std::vector<double> c;
    for (const auto& x : es.Ask()) c.push_back(Rosenbrock(x, 0));
    es.Tell(c);
  }
  EXPECT_EQ(es.stop_reason(), CmaesStop::kMaxEvaluations);
  EXPECT_EQ(es.evaluations(), 100);
  EXPECT_EQ(es.generation(), 10);

  o.max_evaluations = 100000;
  o.max_generations = 7;
  const CmaesResult r = MinimizeCmaes(Rosenbrock, Eigen::VectorXd::Zero(kN), o);
  EXPECT_EQ(r.stop, CmaesStop::kMaxGenerations);
  EXPECT_EQ(r.generations, 7);
  EXPECT_EQ(r.history.size(), 7u);
}

TEST(CmaesTest, StagnationAndFlatCostStops) {
  auto flat = [](const Eigen::VectorXd&, size_t) { return 1.0; };
  CmaesOptions o = BoxOptions();
  o.sigma0 = 1;
  o.tol_fun = 0;
  o.stagnation_generations = 5;
  const CmaesResult r = MinimizeCmaes(flat, Eigen::VectorXd::Zero(kN), o);
  EXPECT_EQ(r.stop, CmaesStop::kStagnation);
  EXPECT_EQ(r.generations, 6);  // best set in generation 1, unchanged in 2..6

  // With tol_fun on, a flat cost ends after 10 + ceil(30 n / lambda) = 40 generations.
  o.tol_fun = 1e-12;
  o.stagnation_generations = 0;
  const CmaesResult t = MinimizeCmaes(flat, Eigen::VectorXd::Zero(kN), o);
  EXPECT_EQ(t.stop, CmaesStop::kTolFun);
  EXPECT_EQ(t.generations, 40);
}

TEST(CmaesTest, AskIsIdempotentAndTracksBestAndMedian) {
  CmaesOptions o = BoxOptions();
  o.sigma0 = 1;
  Cmaes es(Eigen::VectorXd::Zero(kN), o);
  const std::vector<Eigen::VectorXd> first = es.Ask();
  const std::vector<Eigen::VectorXd> again = es.Ask();
  ASSERT_EQ(first.size(), again.size());
  for (size_t k = 0; k < first.size(); ++k) EXPECT_EQ(first[k], again[k]);
  std::vector<double> c = {9, 3, 7, 1, 5, 8, 2, 6, 4, 10};
  es.Tell(c);
  EXPECT_EQ(es.last_best_cost(), 1);
  EXPECT_EQ(es.last_median_cost(), 5.5);
  EXPECT_EQ(es.best_cost(), 1);
  EXPECT_EQ(es.best_x(), first[3]);
  EXPECT_EQ(es.evaluations(), 10);
  EXPECT_EQ(es.generation(), 1);
}

// --- determinism -------------------------------------------------------------

TEST(CmaesTest, SameSeedGivesTheSameSequenceAndOtherSeedsDiffer) {
  CmaesOptions o = BoxOptions();
  o.sigma0 = 1;
  o.seed = 42;
  Cmaes a(Eigen::VectorXd::Zero(kN), o), b(Eigen::VectorXd::Zero(kN), o);
  o.seed = 43;
  Cmaes c(Eigen::VectorXd::Zero(kN), o);
  bool differs = false;
  for (int g = 0; g < 30; ++g) {
    const auto xa = a.Ask();
    const auto xb = b.Ask();
    const auto xc = c.Ask();
    std::vector<double> ca, cc;
    for (size_t k = 0; k < xa.size(); ++k) {
      ASSERT_EQ(xa[k], xb[k]) << "generation " << g << " candidate " << k;  // bitwise
      differs = differs || xa[k] != xc[k];
      ca.push_back(Rosenbrock(xa[k], k));
      cc.push_back(Rosenbrock(xc[k], k));
    }
    a.Tell(ca);
    b.Tell(ca);
    c.Tell(cc);
  }
  EXPECT_TRUE(differs);
  EXPECT_EQ(a.best_x(), b.best_x());
  EXPECT_EQ(a.sigma(), b.sigma());
}

TEST(CmaesTest, OneAndTwoThreadsGiveIdenticalRuns) {
  CmaesOptions o = BoxOptions();
  o.sigma0 = 0.5;
  o.seed = 11;
  o.restarts = 2;
  o.max_evaluations = 8000;
  const CmaesResult r1 = MinimizeCmaes(Rosenbrock, Eigen::VectorXd::Zero(kN), o, 1);
  const CmaesResult r2 = MinimizeCmaes(Rosenbrock, Eigen::VectorXd::Zero(kN), o, 2);
  const CmaesResult r3 = MinimizeCmaes(Rosenbrock, Eigen::VectorXd::Zero(kN), o, 3);
  for (const CmaesResult* r : {&r2, &r3}) {
    EXPECT_EQ(r1.best_x, r->best_x);
    EXPECT_EQ(r1.best_cost, r->best_cost);
    EXPECT_EQ(r1.evaluations, r->evaluations);
    ASSERT_EQ(r1.history.size(), r->history.size());
    for (size_t g = 0; g < r1.history.size(); ++g) {
      EXPECT_EQ(r1.history[g].best_cost, r->history[g].best_cost) << g;
      EXPECT_EQ(r1.history[g].median_cost, r->history[g].median_cost) << g;
      EXPECT_EQ(r1.history[g].sigma, r->history[g].sigma) << g;
    }
  }
}

TEST(CmaesTest, EvaluateParallelPlacesResultsByIndexAndRethrowsTheFirstError) {
  std::vector<Eigen::VectorXd> xs;
  for (int i = 0; i < 37; ++i) xs.push_back(Eigen::VectorXd::Constant(2, i));
  auto f = [](const Eigen::VectorXd& x, size_t index) {
    return 1000.0 * static_cast<double>(index) + x[0];
  };
  for (int threads : {0, 1, 2, 4, 100}) {
    const std::vector<double> c = EvaluateParallel(xs, f, threads);
    ASSERT_EQ(c.size(), xs.size());
    for (size_t i = 0; i < xs.size(); ++i) EXPECT_EQ(c[i], 1001.0 * i) << threads;
  }
  EXPECT_TRUE(EvaluateParallel({}, f, 2).empty());

  std::vector<int> calls(xs.size(), 0);
  auto failing = [&](const Eigen::VectorXd&, size_t index) -> double {
    ++calls[index];  // one writer per index
    if (index == 30 || index == 7) throw std::runtime_error("boom " + std::to_string(index));
    return 0.0;
  };
  try {
    EvaluateParallel(xs, failing, 2);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "boom 7");
  }
  // ParallelFor's semantics: every index below the first failure ran exactly
  // once (so the rethrown error is the serial loop's); none ran twice.
  for (size_t i = 0; i <= 7; ++i) EXPECT_EQ(calls[i], 1) << i;
  for (int n : calls) EXPECT_LE(n, 1);
  // The same error whatever the thread count.
  for (int threads : {1, 3, 8}) {
    std::fill(calls.begin(), calls.end(), 0);
    try {
      EvaluateParallel(xs, failing, threads);
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), "boom 7") << threads;
    }
  }
}

TEST(ParallelForTest, ResolvesZeroToAllCoresAndRunsEveryIndexOnce) {
  EXPECT_EQ(ResolveThreads(3), 3);
  EXPECT_GE(ResolveThreads(0), 1);
  EXPECT_EQ(ResolveThreads(0), ResolveThreads(-1));
  for (int threads : {0, 1, 2, 5}) {
    std::vector<int> hits(101, 0);
    ParallelFor(hits.size(), threads, [&](size_t i) { ++hits[i]; });
    for (size_t i = 0; i < hits.size(); ++i) EXPECT_EQ(hits[i], 1) << i << " " << threads;
  }
  bool called = false;
  ParallelFor(0, 4, [&](size_t) { called = true; });
  EXPECT_FALSE(called);
}

TEST(ParallelForTest, StopsAfterAFailureAndRethrowsTheLowestIndex) {
  for (int threads : {1, 2, 4}) {
    std::vector<int> hits(64, 0);
    try {
      ParallelFor(hits.size(), threads, [&](size_t i) {
        ++hits[i];
        if (i == 5 || i == 6 || i == 40) throw std::out_of_range(std::to_string(i));
      });
      FAIL() << "no exception";
    } catch (const std::out_of_range& e) {
      EXPECT_EQ(std::string(e.what()), "5") << threads;
    }
    for (size_t i = 0; i <= 5; ++i) EXPECT_EQ(hits[i], 1) << i;
    if (threads == 1) {  // serial: nothing after the failure
      for (size_t i = 6; i < hits.size(); ++i) EXPECT_EQ(hits[i], 0) << i;
    }
  }
}

// --- bad input ---------------------------------------------------------------

std::string Why(const CmaesOptions& o, const Eigen::VectorXd& x0) {
  std::string why;
  EXPECT_FALSE(o.IsValidFor(x0, &why));
  return why;
}

TEST(CmaesTest, BadOptionsAreRejectedWithClearMessages) {
  const Eigen::VectorXd x0 = Eigen::VectorXd::Zero(kN);
  std::string why;
  EXPECT_TRUE(BoxOptions().IsValidFor(x0, &why)) << why;

  CmaesOptions o = BoxOptions();
  o.lower[3] = 2;
  o.upper[3] = 1;
  EXPECT_EQ(Why(o, x0), "bounds of coordinate 3 = [2, 1]: need lower < upper");

  o = BoxOptions();
  o.max_evaluations = 0;
  EXPECT_EQ(Why(o, x0), "max_evaluations = 0: must be >= 1");
  o.max_evaluations = 9;
  EXPECT_EQ(Why(o, x0), "max_evaluations = 9 is below one generation (lambda = 10)");
  o = BoxOptions();
  o.max_generations = 0;
  EXPECT_EQ(Why(o, x0), "max_generations = 0: must be >= 1");

  o = BoxOptions();
  Eigen::VectorXd outside = x0;
  outside[2] = 5.5;
  EXPECT_EQ(Why(o, outside), "x0[2] = 5.5 is outside its bounds [-5, 5]");

  o = BoxOptions();
  EXPECT_EQ(Why(o, Eigen::VectorXd::Zero(3)), "x0 has 3 entries but lower/upper have 10");
  o.upper.pop_back();
  EXPECT_EQ(Why(o, x0),
            "lower has 10 entries but upper has 9: give both (same size) or neither");
  EXPECT_EQ(Why(BoxOptions(), Eigen::VectorXd()),
            "x0 is empty: the search needs at least one dimension");

  o = BoxOptions();
  o.lower[0] = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(Why(o, x0), "bounds of coordinate 0 = [-inf, 5]: must be finite");

  o = BoxOptions();
  o.lambda = 1;
  EXPECT_EQ(Why(o, x0), "lambda = 1: must be 0 (default) or >= 2");
  o = BoxOptions();
  o.sigma0 = -1;
  EXPECT_EQ(Why(o, x0), "sigma0 = -1: must be finite and > 0 (or 0 for 0.3 of the box)");
  CmaesOptions unbounded;
  EXPECT_EQ(Why(unbounded, x0),
            "sigma0 = 0 (0.3 of the box) needs bounds; give sigma0 > 0 for an unbounded search");
  o = BoxOptions();
  o.restarts = -1;
  EXPECT_EQ(Why(o, x0), "restarts = -1: must be >= 0");
  o = BoxOptions();
  o.tol_fun = std::nan("");
  EXPECT_EQ(Why(o, x0), "tol_fun = nan: must be >= 0");

  // The constructor refuses them too, with the same reason.
  o = BoxOptions();
  o.max_evaluations = 0;
  try {
    Cmaes es(x0, o);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "invalid CMA-ES options: max_evaluations = 0: must be >= 1");
  }
}

TEST(CmaesDeathTest, NanCostAndWrongCountAbort) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  CmaesOptions o = BoxOptions();
  o.sigma0 = 1;
  EXPECT_DEATH(
      {
        Cmaes es(Eigen::VectorXd::Zero(kN), o);
        es.Ask();
        std::vector<double> c(10, 1.0);
        c[4] = std::nan("");
        es.Tell(c);
      },
      "cost of candidate 4 is nan");
  EXPECT_DEATH(
      {
        Cmaes es(Eigen::VectorXd::Zero(kN), o);
        es.Ask();
        es.Tell(std::vector<double>(9, 1.0));
      },
      "got 9 costs for 10 candidates");
  EXPECT_DEATH(
      {
        Cmaes es(Eigen::VectorXd::Zero(kN), o);
        es.Tell(std::vector<double>(10, 1.0));
      },
      "without a pending Ask");
}

}  // namespace
}  // namespace cmaes_test
}  // namespace trms
