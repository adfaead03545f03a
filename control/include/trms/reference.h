// The reference of one control sample as the trajectory-aware target of the
// RH-LQR sees it (controller key `reference_mode: trajectory`, rh_lqr.h):
// w(t) [rad] and its first two time derivatives [rad/s, rad/s^2].
//
// Scenario::ReferenceTrajectory (scenario.h) computes it from the scenario's
// signals: analytic for sines and constants; steps, pulses, square waves and
// zero-order-hold tables pass through a critically damped second-order
// prefilter of time constant tau (signal.h, SignalTerm::Eval), whose output
// and derivatives are exact closed forms, so no filter state is integrated.
#pragma once

#include "trms/model.h"

namespace trms {

struct ReferenceSample {
  OutputVector w = OutputVector::Zero();       // [rad]
  OutputVector w_dot = OutputVector::Zero();   // [rad/s]
  OutputVector w_ddot = OutputVector::Zero();  // [rad/s^2]
};

}  // namespace trms
