#include "trms/experiment.h"

#include <random>

#include "trms/errors.h"
#include "trms/plot.h"

namespace trms {

Log InputsFromExcitation(const InputSequence& seq) {
  Log log;
  log.source = "excitation";
  log.t = seq.t;
  log.u = seq.u;
  log.x.assign(seq.t.size(), StateVector::Zero());
  return log;
}

Log SimulateExperiment(const Parameters& params, const StateVector& x0, const Log& inputs,
                       const ExperimentOptions& options) {
  const SimulationResult sim = Simulate(params, x0, inputs.t, inputs.u, inputs.d, DisturbanceFn(),
                                        options.simulator);
  if (!sim.outcome.ok()) {
    throw InputError("simulation failed: " + sim.outcome.message);
  }
  Log log;
  log.source = inputs.source;
  log.input = inputs.input;
  log.t = inputs.t;
  log.u = inputs.u;
  log.x = sim.x;
  log.measured = options.columns;
  log.has_disturbance = inputs.has_disturbance;
  log.d = inputs.d;
  if (options.noise_sigma > 0) {
    // A stream of its own, so noise and excitation seeds do not interact.
    std::mt19937_64 rng(options.noise_seed ^ 0x9E3779B97F4A7C15ULL);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (auto& x : log.x) {
      for (int i = 0; i < kNx; ++i) x(i) += options.noise_sigma * NoiseScale(i) * normal(rng);
    }
  }
  for (auto& x : log.x) {
    for (int i = 0; i < kNx; ++i) {
      if (!log.measured[i]) x(i) = 0;
    }
  }
  return log;
}

void PlotLog(const Log& log, const std::string& csv_path, const std::string& png_path,
             const std::string& title) {
  Figure fig;
  fig.title = title;
  auto add = [&](PlotPanel& panel, const std::string& col, const std::string& label) {
    panel.lines.push_back({csv_path, 1, CsvColumn(csv_path, col), label, "lines", ""});
  };
  PlotPanel angles{"angle [rad]", {}, {}};
  PlotPanel rates{"rate [rad/s]", {}, {}};
  PlotPanel rotors{"rotor speed [rad/s]", {}, {}};
  const bool volts = log.input == InputKind::kVoltage;
  PlotPanel inputs{volts ? "voltage [V], disturbance [N m]" : "torque [N m]", {}, {}};
  for (int i = 0; i < kNx; ++i) {
    if (!log.measured[i]) continue;
    PlotPanel& p = i < 2 ? angles : (i < 4 ? rates : rotors);
    add(p, StateName(i), StateName(i));
  }
  add(inputs, InputName(log.input, 0), InputName(log.input, 0));
  add(inputs, InputName(log.input, 1), InputName(log.input, 1));
  if (log.has_disturbance) {
    add(inputs, "d_v", "d_v");
    add(inputs, "d_h", "d_h");
  }
  for (PlotPanel* p : {&angles, &rates, &rotors, &inputs}) {
    if (!p->lines.empty()) fig.panels.push_back(*p);
  }
  RenderFigure(fig, png_path);
}

}  // namespace trms
