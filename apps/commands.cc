#include "commands.h"

namespace trms::app {

void RegisterAllCommands(CLI::App& app, CommandRegistry& registry) {
  RegisterSimulate(app, registry);
  RegisterIdentify(app, registry);
  RegisterCare(app, registry);
}

}  // namespace trms::app
