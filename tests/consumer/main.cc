// Runs the installed adaptive RH-LQR in the consumer's own loop: the plant is
// the consumer's (here trms's CVODE simulator of the model, as a stand-in for
// a rig), the controller is stepped at its delta from hover towards a pitch of
// 0.1 rad. Exit 0 when it gets there within the input box; prints the result.
#include <cmath>
#include <cstdio>
#include <memory>

#include "trms/controller.h"
#include "trms/controller_config.h"
#include "trms/model.h"
#include "trms/parameters.h"
#include "trms/simulator.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer CONTROLLER.yaml\n");
    return 2;
  }
  const trms::ControllerConfig config = trms::LoadControllerConfig(argv[1]);
  const trms::Parameters p = trms::NominalParameters();
  std::unique_ptr<trms::Controller> controller = trms::MakeController(config, p);
  trms::Simulator plant(p);
  plant.Reset(0.0, trms::ComputeEquilibrium(p, 0.0, 0.0).x);
  trms::StateVector x = plant.state();
  const trms::OutputVector w(0.1, 0.0);
  bool in_box = true;
  for (int k = 0; k < 1500; ++k) {  // 15 s
    const trms::InputVector u = controller->Step(k * config.delta, x, w, w);
    in_box = in_box && (u.array() >= config.u_min.array() - 1e-12).all() &&
             (u.array() <= config.u_max.array() + 1e-12).all();
    const trms::AdvanceOutcome out = plant.Advance((k + 1) * config.delta, u, {});
    if (!out.ok()) {
      std::fprintf(stderr, "consumer: plant failed at t = %g s: %s\n", out.t, out.message.c_str());
      return 1;
    }
    x = plant.state();
  }
  std::printf("consumer: alpha_v = %.4f rad (reference 0.1), alpha_h = %.4f rad, inputs in box: %s\n",
              x(0), x(1), in_box ? "yes" : "no");
  return std::abs(x(0) - 0.1) < 0.01 && std::abs(x(1)) < 0.01 && in_box ? 0 : 1;
}
