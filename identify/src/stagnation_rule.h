// The statistical stopping rule of the fit (FitOptions::
// stagnation_cost_change, stagnation_iterations; FitCallback in fit.cc), kept
// apart from Ceres so that a test can feed it sequences of decreases.
//
// At the noise level (cost >= the floor, 0.1 m / 2 for m measurements, the
// residuals in units of their noise) an iteration that lowers the cost by
// less than `stagnation` changes chi^2 = 2 cost by less than 2 stagnation:
// the parameters move by a small fraction of their standard errors. After
// `count` such successful iterations in a row the fit has converged
// statistically; what still moves is a direction the data do not determine,
// which the identifiability analysis then flags. An iteration counts only if
// the decrease still to come, extrapolated geometrically from its decrease
// and the one before (d r / (1 - r), r = d / d_prev; infinite for r >= 1), is
// below `stagnation` too: a crawl along a curved valley lowers the cost by a
// little each iteration, barely shrinking, and adds up (docs/identify.md
// "Stopping": a stop there left constants reported determined 1.7 sigma from
// the optimum the fit was creeping to).
#ifndef TRMS_IDENTIFY_SRC_STAGNATION_RULE_H_
#define TRMS_IDENTIFY_SRC_STAGNATION_RULE_H_

#include <limits>

namespace trms {

class StagnationRule {
 public:
  // stagnation <= 0: never stops.
  StagnationRule(double stagnation, int count, double cost_floor)
      : stagnation_(stagnation), count_(count), cost_floor_(cost_floor) {}

  // One successful iteration ending at `cost` after lowering it by
  // `decrease`; true: stop (the fit has converged statistically).
  bool Stop(double cost, double decrease) {
    if (!(stagnation_ > 0)) return false;
    double rest = 0;
    if (previous_ > 0 && decrease > 0) {
      const double r = decrease / previous_;
      rest = r < 1 ? decrease * r / (1 - r) : std::numeric_limits<double>::infinity();
    }
    previous_ = decrease;
    const bool small = cost >= cost_floor_ && decrease < stagnation_ && rest < stagnation_;
    small_ = small ? small_ + 1 : 0;
    return small_ >= count_;
  }

 private:
  double stagnation_;
  int count_;
  double cost_floor_;
  double previous_ = 0;  // the last successful iteration's decrease
  int small_ = 0;        // such iterations in a row
};

}  // namespace trms

#endif  // TRMS_IDENTIFY_SRC_STAGNATION_RULE_H_
