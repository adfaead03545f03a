// The fit's rotor-speed scale block (speed_scale.h), kept apart from fit.cc:
// the listed channels, their starts and theta (q = exp(theta) = scale /
// start, one Ceres parameter block when non-empty), and the steps of
// FitParameters that touch it.
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <ceres/cost_function.h>

#include "trms/fit.h"
#include "trms/offsets.h"
#include "trms/speed_scale.h"

namespace trms {

struct SpeedScaleBlock {
  std::vector<int> channels;
  std::array<double, kNx> start{};
  // Inline (not on the heap) like FitProblem::theta: Ceres orders blocks by
  // address, and a fixed place keeps that order the same from run to run.
  std::array<double, kNx> theta{};  // the first channels.size() entries are the block

  bool empty() const { return channels.empty(); }
  // q of channel c (1 when its scale is not fitted).
  double Factor(int c) const;
  // Whether a log measuring `measured` has a scaled channel.
  bool Scales(const std::array<bool, kNx>& measured) const;
  // From the fit's input; one more unknown per channel in *dof (throws
  // InputError when no degree of freedom is left).
  void Init(const SpeedScaleInput& in, long measurements, long* dof);
  // `inner` (without the loss) wrapped by SpeedScaleSegmentCost; owns it.
  ceres::CostFunction* Wrap(ceres::CostFunction* inner, const SegmentData& data) const;
  // A segment state x~ as the fit holds it for a log with a scaled channel
  // (SpeedScaleSegmentCost) -> the state in rad/s (each scaled rotor speed
  // times q).
  void ToModelUnits(double* state) const;
  // The fitted values into *res; its logs' segment states and x0 into rad/s.
  void Collect(FitResult* res) const;
  // Standard errors from the profiled information (the scales' entries start
  // at `first`, after the offsets); a warning for the undetermined ones.
  void StoreErrors(const OffsetInformation& info, size_t first, FitResult* res) const;
};

}  // namespace trms
