// Built-in identification experiments around the hover input (docs/model.md):
// piecewise-constant (zero-order hold) input sequences at a fixed dt, seed
// reproducible, always inside the input bounds.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "trms/model.h"

namespace trms {

enum class ExcitationType { kMultisine, kPrbs, kChirp, kStep };
// "multisine", "prbs", "chirp", "step"; throws InputError otherwise.
ExcitationType ParseExcitationType(const std::string& name);

struct ExcitationOptions {
  ExcitationType type = ExcitationType::kMultisine;
  double duration = 60.0;     // [s]
  double dt = 0.01;           // sample time [s]
  uint64_t seed = 1;
  // Peak deviation from the hover input [N m] ([V] for a voltage model, see
  // DefaultExcitation). The default main-motor amplitude
  // moves the pitch by about +-0.1 rad on the Table I model.
  double amplitude_m = 0.005;
  double amplitude_t = 0.003;
  double f_min = 0.02;        // lowest frequency (multisine, chirp) [Hz]
  double f_max = 1.0;         // highest frequency [Hz]
  int num_frequencies = 12;   // multisine lines, log-spaced in [f_min, f_max]
  double prbs_hold = 0.5;     // PRBS minimum hold time [s]
  double step_hold = 5.0;     // step: time between level changes [s]
  double u_min[kNu] = {-0.03, -0.01};  // input bounds [N m] (docs/model.md's U; [V]: see above)
  double u_max[kNu] = {0.03, 0.01};
  bool IsValid(std::string* why) const;
};

// The defaults above in the input unit of the model `p`: unchanged for a
// torque-input model; for a voltage-input one the amplitudes and bounds are
// the same torques in volts (divided by kum, kut), i.e. the same physical
// experiment. (`trms simulate --amplitude-m/-t` are then in V.)
ExcitationOptions DefaultExcitation(const Parameters& p);

struct InputSequence {
  std::vector<double> t;        // t_k = k dt
  std::vector<InputVector> u;   // applied on [t_k, t_k + dt)
};

// u(t) = u_hover + excitation(t), clipped to the bounds.
InputSequence MakeExcitation(const InputVector& u_hover, const ExcitationOptions& options);

// Per-channel scale of the measurement noise: sigma_i = sigma * NoiseScale(i).
// Angles 1, rates 10, rotor speeds 100: `--noise 0.001` is 1 mrad on the
// angles, 0.01 rad/s on their rates and 0.1 rad/s on the rotor speeds.
double NoiseScale(int state_index);

}  // namespace trms
