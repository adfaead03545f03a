#include "trms/robust_tuning.h"

#include <memory>

#include "trms/closed_loop.h"
#include "trms/controller.h"
#include "trms/errors.h"
#include "trms/io.h"

namespace trms {

namespace {

// +1: the constant grows in the "harder" corner, -1: it shrinks
// (data/scenarios/mismatch15.yaml's directions).
struct Direction {
  int index;
  int sign;
};

const std::vector<Direction>& HarderDirections() {
  static const std::vector<Direction> d = {
      {kA1, +1}, {kA2, +1}, {kA3, +1}, {kA4, +1}, {kA5, +1}, {kA6, +1}, {kA7, +1},
      {kB1, +1}, {kB2, -1}, {kKfv, -1}, {kKfh, -1}, {kKtv, +1}, {kKtm, +1}, {kKth, +1},
      {kKtt, +1}, {kBv, +1}, {kBh, -1}, {kFv, +1}, {kFh, +1}, {kBmr, +1}, {kBtr, +1},
      {kCc, +1}, {kKg, +1}, {kKfvNeg, -1}, {kKfhNeg, -1}, {kKtvNeg, +1}, {kKtmNeg, +1},
      {kKthNeg, +1}, {kKttNeg, +1}};
  return d;
}

// SplitMix64 (as plant_sampler.cc): the corner k's signs from (seed, k).
uint64_t Mix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

}  // namespace

std::vector<Parameters> CornerPlants(const Parameters& model, double spread, int count,
                                     uint64_t seed) {
  std::vector<Parameters> plants;
  const std::vector<Direction>& dirs = HarderDirections();
  for (int k = 0; k < count; ++k) {
    Parameters p = model;
    uint64_t bits = Mix(seed ^ Mix(static_cast<uint64_t>(k)));
    for (size_t i = 0; i < dirs.size(); ++i) {
      int sign = dirs[i].sign;
      if (k == 1) sign = -sign;
      if (k >= 2) {
        if (i % 64 == 0 && i > 0) bits = Mix(bits);
        sign = ((bits >> (i % 64)) & 1) ? +1 : -1;
      }
      p[dirs[i].index] *= 1.0 + sign * spread;
    }
    const std::vector<std::string> problems = ValidateParameters(p);
    if (!problems.empty()) {
      throw InputError("robust family: the +-" + FormatDouble(100 * spread) + " % plant " +
                       std::to_string(k) + " is not a valid parameter set: " + problems[0]);
    }
    plants.push_back(p);
  }
  return plants;
}

std::vector<std::string> TuningPlantNames(const TuningOptions& options) {
  std::vector<std::string> names;
  const std::string pct = FormatDouble(100 * options.family_spread);
  for (int k = 0; k < options.robust; ++k) {
    if (options.family == PlantFamily::kDistribution) {
      names.push_back("draw" + std::to_string(k));
    } else if (k == 0) {
      names.push_back("harder" + pct);
    } else if (k == 1) {
      names.push_back("softer" + pct);
    } else {
      names.push_back("corner" + std::to_string(k));
    }
  }
  return names;
}

std::vector<PlantScenarioOutcome> RobustnessOutcomes(
    const Parameters& model, const ControllerConfig& config,
    const std::vector<Scenario>& scenarios, const std::vector<Parameters>& plants,
    const std::vector<std::string>& names, const TuningOptions& options) {
  TRMS_DEMAND(names.size() == plants.size());
  std::vector<PlantScenarioOutcome> out;
  auto run = [&](const std::string& name, const Parameters* plant) {
    for (const Scenario& sc : scenarios) {
      PlantScenarioOutcome o;
      o.plant = name;
      o.scenario = sc.name;
      const Parameters p = sc.PlantFrom(plant ? *plant : (sc.plant ? *sc.plant : model));
      std::unique_ptr<Controller> ctrl = MakeController(config, model);
      const ClosedLoopResult r = RunClosedLoop(sc, p, *ctrl, options.closed_loop);
      o.ok = r.ok();
      if (!o.ok) o.failure = r.message;
      out.push_back(o);
    }
  };
  run("nominal", nullptr);
  for (size_t k = 0; k < plants.size(); ++k) run(names[k], &plants[k]);
  return out;
}

std::vector<PlantScenarioOutcome> Regressions(const std::vector<PlantScenarioOutcome>& start,
                                              const std::vector<PlantScenarioOutcome>& tuned) {
  TRMS_DEMAND(start.size() == tuned.size());
  std::vector<PlantScenarioOutcome> out;
  for (size_t i = 0; i < start.size(); ++i) {
    if (start[i].ok && !tuned[i].ok) out.push_back(tuned[i]);
  }
  return out;
}

RobustnessCheck GuardAgainstRegressions(const Parameters& model, const ControllerConfig& start,
                                        const std::vector<ControllerConfig>& ranked,
                                        const std::vector<Scenario>& scenarios,
                                        const std::vector<Parameters>& plants,
                                        const TuningOptions& options, int* chosen) {
  RobustnessCheck check;
  check.performed = true;
  const std::vector<std::string> names = TuningPlantNames(options);
  check.plants.push_back("nominal");
  check.plants.insert(check.plants.end(), names.begin(), names.end());
  const std::vector<PlantScenarioOutcome> base =
      RobustnessOutcomes(model, start, scenarios, plants, names, options);
  for (const PlantScenarioOutcome& o : base) check.start_failures += o.ok ? 0 : 1;
  *chosen = -1;
  check.returned = "start";
  for (size_t i = 0; i < ranked.size(); ++i) {
    ++check.candidates_checked;
    const std::vector<PlantScenarioOutcome> reg =
        Regressions(base, RobustnessOutcomes(model, ranked[i], scenarios, plants, names, options));
    if (i == 0) check.regressions = reg;
    if (reg.empty()) {
      *chosen = static_cast<int>(i);
      check.returned = i == 0 ? "best" : "candidate";
      check.returned_rank = static_cast<int>(i);
      break;
    }
  }
  return check;
}

}  // namespace trms
