// An open-loop-unstable beam logged in closed loop, for the tests of the
// k-step prediction (tests/identify/prediction_test.cc) and of the report
// (tests/cli/identify_cli_test.cc).
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "test_util.h"
#include "trms/care.h"
#include "trms/excitation.h"
#include "trms/fit.h"
#include "trms/log.h"
#include "trms/model.h"
#include "trms/parameters.h"
#include "trms/simulator.h"

namespace trms::testing {

// A rig whose voltage logs come from trms's own model with the actuator.
inline Parameters WithActuator(Parameters p, double kum, double kut) {
  p.structure.input = InputKind::kVoltage;
  p.kum = kum;
  p.kut = kut;
  return p;
}

// The example rig with a gravity moment that makes the hover at a pitch of
// 0.6 rad open-loop unstable (b1 sin > b2 cos there).
inline Parameters UnstableRig() {
  Parameters p = LoadParameters(SourcePath("data/params/true_example.yaml"));
  p[kB1] = 0.08;
  p[kB2] = 0.02;
  return p;
}
inline constexpr double kHoverPitch = 0.6;

// Every free constant x 100 or / 100 off the truth (alternating; the
// inertias so that M stays positive definite: a1, a4, a5 up, a2, a3, a6, a7
// down; ah0 down to stay in its domain): nobody's good start.
inline Parameters FarStart(const Parameters& truth, const ParameterSpec& spec) {
  Parameters p = truth;
  int n = 0;
  for (int i : spec.FreeIndices()) {
    double f = (n++ % 2 == 0) ? 100.0 : 0.01;
    if (i == kA1 || i == kA4 || i == kA5) f = 100.0;
    if (i == kA2 || i == kA3 || i == kA6 || i == kA7 || i == kAh0) f = 0.01;
    p[i] *= f;
  }
  return p;
}

// A closed-loop experiment: LQR state feedback at the hover (designed on the
// true model, acting on the noisy measured state every 10 ms) plus an
// excitation dither; the log keeps `columns`.
inline Log ClosedLoopLog(const Parameters& p, ExcitationType type, uint64_t seed, double duration,
                  double noise, const std::string& columns) {
  const Equilibrium eq = ComputeEquilibrium(p, kHoverPitch, 0);
  EXPECT_TRUE(eq.converged);
  const Linearization lin = Linearize(p, eq.x, eq.u);
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(kNx, kNx);
  Q.diagonal() << 1, 0.01, 0.1, 0.001, 1e-6, 1e-6;
  // A voltage-input rig: the same physical loop (R and the dither in volts).
  const bool volts = p.structure.input == InputKind::kVoltage;
  const double gain[kNu] = {volts ? p.kum : 1.0, volts ? p.kut : 1.0};
  Eigen::MatrixXd R = Eigen::MatrixXd::Identity(kNu, kNu) * 100;
  R(0, 0) *= gain[0] * gain[0];
  R(1, 1) *= gain[1] * gain[1];
  const CareResult care = SolveCare(lin.A, lin.B, Q, R);
  EXPECT_EQ(care.status, CareStatus::kSuccess) << care.message;
  ExcitationOptions eo = DefaultExcitation(p);
  eo.type = type;
  eo.duration = duration;
  eo.seed = seed;
  eo.amplitude_m = 0.006 / gain[0];
  eo.amplitude_t = 0.006 / gain[1];
  const InputSequence dither = MakeExcitation(eq.u, eo);
  for (int j = 0; j < kNu; ++j) {
    EXPECT_LT(std::abs(eq.u(j)), 0.7 * eo.u_max[j]) << "the hover input leaves no room to control";
  }
  SimulatorOptions so;
  so.rtol = 1e-9;
  so.atol = 1e-11;
  Simulator sim(p, so);
  sim.Reset(0, eq.x);
  std::mt19937_64 rng(seed ^ 0x5bd1e995ULL);
  std::normal_distribution<double> normal(0, 1);
  Log log;
  log.source = "closed_loop_" + std::to_string(seed);
  log.input = p.structure.input;
  log.measured = ParseStateColumns(columns);
  const size_t n = dither.t.size();
  for (size_t k = 0; k < n; ++k) {
    StateVector y = sim.state();
    for (int i = 0; i < kNx; ++i) y(i) += noise * NoiseScale(i) * normal(rng);
    InputVector u = dither.u[k] - care.K * (y - eq.x);
    u(0) = std::clamp(u(0), eo.u_min[0], eo.u_max[0]);
    u(1) = std::clamp(u(1), eo.u_min[1], eo.u_max[1]);
    log.t.push_back(dither.t[k]);
    log.u.push_back(u);
    StateVector logged = y;
    for (int i = 0; i < kNx; ++i) {
      if (!log.measured[i]) logged(i) = 0;
    }
    log.x.push_back(logged);
    if (k + 1 < n) {
      const AdvanceOutcome o = sim.Advance(dither.t[k + 1], u, DisturbanceFn());
      EXPECT_TRUE(o.ok()) << o.message;
      if (!o.ok()) break;
    }
  }
  return log;
}

}  // namespace trms::testing
