// Robust tuning (`trms tune` without --nominal): the family of perturbed
// plants every candidate is scored on, and the guard that checks the tuned
// controller against its start on that family after the search.
//
// The ±15 % family (PlantFamily::kCorners, used when no identification
// report is given): plant 0 moves every identified constant 15 % in the
// direction that makes the loop harder for a controller designed on the model
// (the same directions as data/scenarios/mismatch15.yaml: inertias a1..a7 and
// the cos gravity moment b1 +, the restoring sin moment b2 -, thrust
// coefficients kfv, kfh (and their *_neg) - (less authority), drag/torque
// coefficients, frictions, Cc, kg +, Bh -); plant 1 moves every one the
// other way (more authority, less inertia: an over-aggressive gain fails
// there); plant k >= 2 a seeded corner: each constant independently up or
// down. Two corners by default: the two extreme ones bound what a ±15 %
// model error does to the loop's gain and phase, at 3x the nominal cost
// (nominal + 2 plants).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "trms/parameters.h"
#include "trms/tuning.h"

namespace trms {

// The `count` plants of the ±`spread` corner family around `model` (see
// above). Throws InputError when a corner is not a valid parameter set.
std::vector<Parameters> CornerPlants(const Parameters& model, double spread, int count,
                                     uint64_t seed);

// Names of TuningPlants(options, model)'s plants, in order ("harder15",
// "softer15", "corner2", ... for the corners; "draw0", ... for draws).
std::vector<std::string> TuningPlantNames(const TuningOptions& options);

// `config` on every scenario on the nominal plant (each scenario's own, else
// the model) and on each of `plants` (named by `names`).
std::vector<PlantScenarioOutcome> RobustnessOutcomes(
    const Parameters& model, const ControllerConfig& config,
    const std::vector<Scenario>& scenarios, const std::vector<Parameters>& plants,
    const std::vector<std::string>& names, const TuningOptions& options);

// The (plant, scenario) pairs where `start` succeeded and `tuned` failed
// (both from RobustnessOutcomes with the same arguments); tuned's failure text.
// (PlantScenarioOutcome and RobustnessCheck are in tuning.h.)
std::vector<PlantScenarioOutcome> Regressions(const std::vector<PlantScenarioOutcome>& start,
                                              const std::vector<PlantScenarioOutcome>& tuned);

// Picks the first of `ranked` (best first) that fails nowhere the start
// succeeds; `chosen` receives its index, or -1 for the start. `start_outcomes`
// are the start's RobustnessOutcomes.
RobustnessCheck GuardAgainstRegressions(const Parameters& model, const ControllerConfig& start,
                                        const std::vector<ControllerConfig>& ranked,
                                        const std::vector<Scenario>& scenarios,
                                        const std::vector<Parameters>& plants,
                                        const TuningOptions& options, int* chosen);

}  // namespace trms
