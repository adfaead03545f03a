// The subcommands of the trms CLI. Each lives in its own cmd_<name>.cc and is
// registered in commands.cc.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace trms::app {

// Exit codes scripts can rely on (README "Exit codes").
constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;  // ran, but a verdict failed (validate) or a fit failed
constexpr int kExitError = 2;   // bad input, usage error, I/O error

// Holds the action of the subcommand that was selected.
class CommandRegistry {
 public:
  void Add(CLI::App* sub, std::function<int()> action) { entries_.push_back({sub, std::move(action)}); }
  int Run() const {
    for (const auto& e : entries_) {
      if (e.sub->parsed()) return e.action();
    }
    return kExitError;
  }

 private:
  struct Entry {
    CLI::App* sub;
    std::function<int()> action;
  };
  std::vector<Entry> entries_;
};

void RegisterAllCommands(CLI::App& app, CommandRegistry& registry);

// One function per subcommand (cmd_<name>.cc).
void RegisterSimulate(CLI::App& app, CommandRegistry& registry);
void RegisterIdentify(CLI::App& app, CommandRegistry& registry);
void RegisterCare(CLI::App& app, CommandRegistry& registry);
void RegisterValidate(CLI::App& app, CommandRegistry& registry);
void RegisterTune(CLI::App& app, CommandRegistry& registry);
void RegisterPipeline(CLI::App& app, CommandRegistry& registry);

}  // namespace trms::app
