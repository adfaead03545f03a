#include "commands.h"

namespace trms::app {

void RegisterAllCommands(CLI::App& app, CommandRegistry& registry) {
  RegisterSimulate(app, registry);
  RegisterIdentify(app, registry);
  RegisterCare(app, registry);
  RegisterValidate(app, registry);
  RegisterTune(app, registry);
  RegisterPipeline(app, registry);
}

}  // namespace trms::app
