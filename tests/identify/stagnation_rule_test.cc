// The statistical stopping rule (identify/src/stagnation_rule.h) on
// sequences of decreases: a fit converging geometrically stops, a crawl
// does not (the decreases of a measured one, docs/identify.md "Stopping").
#include <vector>

#include <gtest/gtest.h>

#include "../../identify/src/stagnation_rule.h"

namespace trms {
namespace stagnation_rule_test {
namespace {

constexpr double kStagnation = 0.05;
constexpr int kCount = 3;
constexpr double kFloor = 1000;

// The iteration (0-based) at which the rule stops, or -1.
int StopsAt(StagnationRule rule, double cost, const std::vector<double>& decreases) {
  for (size_t k = 0; k < decreases.size(); ++k) {
    cost -= decreases[k];
    if (rule.Stop(cost, decreases[k])) return static_cast<int>(k);
  }
  return -1;
}

TEST(StagnationRule, AConvergingFitStopsAtItsThirdSmallIteration) {
  const StagnationRule rule(kStagnation, kCount, kFloor);
  EXPECT_EQ(StopsAt(rule, 3700, {100, 5, 0.3, 0.02, 0.001, 1e-4, 1e-5}), 5);
}

// The anchor fit's last iterations on two 6 s tacho logs (seeds 41, 42,
// --loose-continuity 0): each below 0.05 from 0.048 on, shrinking by ~0.93 an
// iteration. Three in a row below 0.05 stopped it before; what is still to
// come (~0.5) keeps it going now.
TEST(StagnationRule, ACrawlDoesNotStop) {
  const std::vector<double> crawl = {0.2616, 0.2122, 0.1743, 0.1452, 0.1226, 0.1049, 0.0909,
                                     0.0797, 0.0707, 0.0633, 0.0573, 0.0522, 0.0480, 0.0443,
                                     0.0412, 0.0385, 0.0361};
  EXPECT_EQ(StopsAt(StagnationRule(kStagnation, kCount, kFloor), 3604, crawl), -1);
  // The rule without the extrapolation would have stopped at 0.0412.
  int below = 0, old_stop = -1;
  for (size_t k = 0; k < crawl.size() && old_stop < 0; ++k) {
    below = crawl[k] < kStagnation ? below + 1 : 0;
    if (below == kCount) old_stop = static_cast<int>(k);
  }
  EXPECT_EQ(old_stop, 14);
}

TEST(StagnationRule, AGrowingDecreaseStartsTheCountAgain) {
  const StagnationRule rule(kStagnation, kCount, kFloor);
  // Two small ones, a larger one (r > 1: the rest is unbounded), then three.
  EXPECT_EQ(StopsAt(rule, 3700, {1, 0.01, 0.001, 0.004, 1e-4, 1e-5, 1e-6, 1e-7}), 6);
}

TEST(StagnationRule, NeverBelowTheNoiseFloorOrWhenDisabled) {
  const std::vector<double> converging = {100, 5, 0.3, 0.02, 0.001, 1e-4, 1e-5, 1e-6};
  EXPECT_EQ(StopsAt(StagnationRule(kStagnation, kCount, kFloor), 500, converging), -1);
  EXPECT_EQ(StopsAt(StagnationRule(0, kCount, kFloor), 3700, converging), -1);
}

}  // namespace
}  // namespace stagnation_rule_test
}  // namespace trms
