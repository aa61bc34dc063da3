// Self-registering subcommands: each command_<name>.cc defines one static NIR_REGISTER_COMMAND, so
// the program's main knows no subcommand by name.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace nir::app {

// Adds the subcommand to `app` and returns the callback to run when it was chosen. The callback
// returns the process exit code; it may throw, in which case main prints the one-line reason.
using CommandSetup = std::function<std::function<int()>(CLI::App& app)>;

struct CommandEntry {
  std::string name;
  CommandSetup setup;
};

std::vector<CommandEntry>& CommandRegistry();

struct CommandRegistrar {
  CommandRegistrar(std::string name, CommandSetup setup) {
    CommandRegistry().push_back({std::move(name), std::move(setup)});
  }
};

}  // namespace nir::app

#define NIR_REGISTER_COMMAND(name, setup) \
  static ::nir::app::CommandRegistrar nir_command_registrar_##name(#name, setup)
