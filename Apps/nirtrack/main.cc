// nirtrack: the NIRTracker pipeline without Slicer. Subcommands live in command_*.cc.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <exception>
#include <iostream>
#include <map>

#include "command_registry.h"

int main(int argc, char** argv) {
  // Every message goes to stderr: stdout carries data (`track` and `detect` write JSON Lines there).
  spdlog::set_default_logger(spdlog::stderr_color_mt("nirtrack"));
  CLI::App app{"nirtrack: near-infrared stereo optical tracker (NIRTracker)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "nirtrack 0.1.0");
  auto& registry = nir::app::CommandRegistry();
  std::sort(registry.begin(), registry.end(),
            [](const auto& a, const auto& b) { return a.name < b.name; });
  std::map<CLI::App*, std::function<int()>> runs;
  for (auto& entry : registry) {
    auto* sub = app.add_subcommand(entry.name);
    runs[sub] = entry.setup(*sub);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "nirtrack: " << e.what() << "\n";
    return e.get_exit_code() == 0 ? 2 : e.get_exit_code();
  }
  for (auto& [sub, run] : runs) {
    if (!sub->parsed()) continue;
    try {
      return run();
    } catch (const std::exception& e) {
      std::cerr << "nirtrack " << sub->get_name() << ": " << e.what() << "\n";
      return 1;
    }
  }
  return 2;
}
