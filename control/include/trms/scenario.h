// Scenario files (YAML, data/scenarios/*.yaml): what a closed-loop run
// simulates and how `trms validate` judges it.
//
//   name:       fig4                    # identifier (letters, digits, '_', '-', '.')
//   duration:   60                      # [s], > 0
//   x0:         [0, 0, 0, 0, 0, 0]      # initial plant state (6 numbers, docs/model.md's order,
//                                       # |alpha_v| < pi/2), or
//                                       # `hover` (the plant's ComputeEquilibrium(p, 0, 0)) or
//                                       # `rest` (RestState(p): rotors off, pitch on gravity)
//   reference:  {alpha_v: SIGNAL, alpha_h: SIGNAL}   # w(t) [rad]          (signal.h)
//   disturbance: {d_v: SIGNAL, d_h: SIGNAL}          # d(t) [N m], docs/model.md's d
//   transient:  10                      # [s], metrics "after transient" start here; in [0, duration)
//   noise:      {sigma: 0.001, seed: 1} # optional measurement noise added to the state the
//                                       # controller sees: sigma a number (per channel
//                                       # sigma * NoiseScale(i), as `trms simulate --noise`) or
//                                       # 6 numbers (absolute sigma per state); seed optional (1)
//   measurement:                        # optional: what a rig measures, for a controller with a
//     channels: [alpha_v, alpha_h]      # state estimator (controller key `estimator`): these
//                                       # channels (state names; the estimator's `measured`, in
//                                       # its order), sampled at the controller's delta (0.01 s:
//                                       # 100 Hz); a controller without one gets the full state
//     noise: {sigma: {alpha_v: 0.0005}, seed: 1}   # optional: Gaussian noise, absolute std dev
//                                       # per channel (absent channels 0), added before
//     quantization: {counts_per_rev: 2048}         # optional: encoder angles rounded to
//                                       # 2 pi / counts_per_rev rad; `step: {channel: size}`
//                                       # rounds any channel to multiples of size (its unit)
//                                       # (exclusive with `noise` on the state above)
//   plant:      ../params/table1.yaml   # optional plant parameter file (relative to this file);
//                                       # absent: the plant is the controller's model
//   plant_scale: {kfv: 0.85, a1: 1.15}  # optional: factors (> 0) on named parameters of the
//                                       # plant the run uses (the plant file, else the
//                                       # controller's model; also trms validate's --plant
//                                       # and Monte-Carlo draws): a mismatch relative to
//                                       # whatever model is validated or tuned
//   thresholds:                         # optional: metric -> channel -> bound (kept for
//     rmse_after_transient: {alpha_v: 0.05, alpha_h: 0.1}   # `trms validate`)
//
// Every error names file:line and the key: unknown or missing keys, non-numeric
// values, a bad x0, signals (signal.h), a plant file that does not load
// (its own message, prefixed by where the scenario names it).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "trms/model.h"
#include "trms/parameters.h"
#include "trms/reference.h"
#include "trms/signal.h"

namespace trms {

enum class InitialStateKind { kExplicit, kHover, kRest };

struct MeasurementNoise {
  bool enabled = false;
  StateVector sigma = StateVector::Zero();  // absolute standard deviation per state [rad, rad/s]
  uint64_t seed = 1;
};

// The scenario's `measurement`: y = Q(x_channels + noise), Q rounding to step.
struct MeasurementModel {
  bool enabled = false;
  std::vector<int> channels;                 // state indices in order
  StateVector sigma = StateVector::Zero();   // absolute std dev per state (at the channels)
  StateVector step = StateVector::Zero();    // quantisation step per state, 0: none
  uint64_t seed = 1;
  std::string where;                         // file:line of `measurement`
};

struct Threshold {
  std::string metric;   // e.g. rmse_after_transient
  std::string channel;  // e.g. alpha_v
  double bound = 0;
  std::string where;    // file:line of the bound, for later messages
};

struct Scenario {
  std::string source;  // the file it was read from
  std::string name;
  double duration = 0;   // [s]
  double transient = 0;  // [s]
  InitialStateKind x0_kind = InitialStateKind::kExplicit;
  StateVector x0 = StateVector::Zero();  // when kExplicit
  Signal reference[kNy];    // w(t): alpha_v, alpha_h [rad]
  Signal disturbance[kNd];  // d(t): d_v, d_h [N m]
  MeasurementNoise noise;
  MeasurementModel measurement;
  std::string plant_path;           // resolved; empty when the scenario names no plant
  std::optional<Parameters> plant;  // loaded from plant_path
  // plant_scale: (parameter index, factor) in file order, and where each is.
  std::vector<std::pair<int, double>> plant_scale;
  std::string plant_scale_where;
  std::vector<Threshold> thresholds;  // in file order

  OutputVector Reference(double t) const;
  // w(t) and its derivatives for the trajectory-aware target (reference.h),
  // the jumps prefiltered with time constant tau >= 0 [s] (signal.h, Eval).
  ReferenceSample ReferenceTrajectory(double t, double tau) const;
  DisturbanceVector Disturbance(double t) const;
  // x0 for a plant with parameters p (hover and rest depend on them). Throws
  // InputError when x0 is `hover` and p has no hover equilibrium.
  StateVector InitialState(const Parameters& p) const;

  // The plant of a run: `base` (the plant file's, --plant's, a Monte-Carlo
  // draw's or the controller's model) times plant_scale. Throws InputError
  // (naming plant_scale's file:line) when the scaled set fails
  // ValidateParameters (e.g. a mass matrix no longer positive definite).
  Parameters PlantFrom(const Parameters& base) const;
};

// Reads a scenario file; throws trms::InputError (see above).
Scenario LoadScenario(const std::string& path);

// Parses the text of a scenario's csv term (header `t,value`, strictly
// increasing t, finite numbers; a UTF-8 BOM accepted) into term->table_t/_v;
// throws InputError naming file:line. (LoadScenario reads the file; the fuzz
// target tests/fuzz/fuzz_scenario_csv.cc calls this directly.)
constexpr double kMaxCsvTermMagnitude = 1e9;  // |t| and |value| of a csv term
void ParseSignalCsvTable(const std::string& text, const std::string& file, SignalTerm* term);

// The most control steps (duration / delta) one closed-loop run may take: a
// run keeps ~26 numbers per step, so 1e6 steps are ~200 MB.
constexpr double kMaxClosedLoopSteps = 1e6;

// A scenario run by a controller of sample time `delta` (read from
// `controller_source`) must take at least one control step, at least one after
// its transient, and at most kMaxClosedLoopSteps; else InputError naming the
// scenario's file, the keys and the limit.
void CheckScenarioSteps(const Scenario& s, double delta, const std::string& controller_source);

}  // namespace trms
