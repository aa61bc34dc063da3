// nirtrack tools --check F...: validates tool definitions and reports which tools a tracker can tell
// apart (docs/interfaces.md). Exit 0 when every file is valid and every tool is identifiable (by its
// geometry, or by its facing side); 1 on an invalid file; 3 when some tools cannot be told apart.
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "Geometry/tool_symmetry.h"
#include "command_registry.h"

namespace {

struct ToolsArguments {
  std::vector<std::string> paths;
  bool check = false;
  double tolerance_mm = 0.5;
  bool json = false;
};

nlohmann::json CoincidenceJson(const nir::RigidCoincidence& c) {
  const Eigen::AngleAxisd rotation(c.second_from_first.linear());
  return {{"first", c.first},
          {"second", c.second},
          {"permutation", c.permutation},
          {"rotation_deg", rotation.angle() * 180.0 / M_PI},
          {"rms_mm", c.rms_mm},
          {"facing_angle_deg", std::isnan(c.facing_angle_deg) ? nlohmann::json() : nlohmann::json(c.facing_angle_deg)},
          {"facing_distinguishes", c.facing_distinguishes}};
}

int RunTools(const ToolsArguments& args) {
  if (!args.check) throw std::invalid_argument("nothing to do: use --check F...");
  const std::vector<nir::ToolDefinition> tools = nir::LoadToolDefinitions(args.paths);
  const nir::ToolSetReport report = nir::CheckToolSet(tools, args.tolerance_mm);
  bool ambiguous = false;
  for (const auto& c : report.coincidences) ambiguous = ambiguous || !c.facing_distinguishes;
  for (const auto& c : report.self_symmetries) ambiguous = ambiguous || !c.facing_distinguishes;

  if (args.json) {
    nlohmann::json out;
    out["tools"] = nlohmann::json::array();
    for (const auto& t : tools) {
      out["tools"].push_back({{"name", t.name}, {"file", t.source_path}, {"markers", t.markers.size()},
                              {"has_tip", t.tip.has_value()}, {"min_visible_markers", t.min_visible_markers}});
    }
    out["coincidences"] = nlohmann::json::array();
    for (const auto& c : report.coincidences) out["coincidences"].push_back(CoincidenceJson(c));
    out["self_symmetries"] = nlohmann::json::array();
    for (const auto& c : report.self_symmetries) out["self_symmetries"].push_back(CoincidenceJson(c));
    out["pairs"] = nlohmann::json::array();
    for (const auto& p : report.pairs) {
      out["pairs"].push_back({{"first", p.first}, {"second", p.second}, {"congruent", p.congruent},
                              {"smallest_distinguishing_difference_mm", p.smallest_distinguishing_difference_mm}});
    }
    out["tolerance_mm"] = args.tolerance_mm;
    out["identifiable"] = !ambiguous;
    std::cout << out.dump(2) << "\n";
    return ambiguous ? 3 : 0;
  }

  for (const auto& t : tools) {
    std::cout << fmt::format("{:<12} {} markers{}  ok  ({})\n", t.name, t.markers.size(), t.tip ? ", tip" : "",
                             t.source_path);
  }
  auto describe = [](const nir::RigidCoincidence& c) {
    const Eigen::AngleAxisd rotation(c.second_from_first.linear());
    std::string perm;
    for (std::size_t i = 0; i < c.permutation.size(); ++i) {
      perm += fmt::format("{}{}->{}", i ? " " : "", i + 1, c.permutation[i] + 1);
    }
    std::string facing = std::isnan(c.facing_angle_deg)
                             ? "no facing side given: cannot be told apart"
                             : fmt::format("facing sides {:.0f} deg apart: {}", c.facing_angle_deg,
                                           c.facing_distinguishes ? "told apart by the side seen"
                                                                  : "NOT told apart");
    return fmt::format("rotation {:.1f} deg, markers {} (rms {:.3f} mm); {}", rotation.angle() * 180.0 / M_PI,
                       perm, c.rms_mm, facing);
  };
  for (const auto& c : report.coincidences) {
    std::cout << fmt::format("same rigid body: {} and {}: {}\n", c.first, c.second, describe(c));
  }
  for (const auto& c : report.self_symmetries) {
    std::cout << fmt::format("self-symmetric:  {}: {}\n", c.first, describe(c));
  }
  for (const auto& p : report.pairs) {
    std::cout << fmt::format("pair {} / {}: {}, segment lengths differ by up to {:.2f} mm\n", p.first, p.second,
                             p.congruent ? "congruent" : "distinct", p.smallest_distinguishing_difference_mm);
  }
  std::cout << (ambiguous ? "some tools cannot be told apart\n" : "every tool is identifiable\n");
  return ambiguous ? 3 : 0;
}

}  // namespace

NIR_REGISTER_COMMAND(tools, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<ToolsArguments>();
  app.description("Validate tool definitions and report tools a rigid motion maps onto each other");
  app.add_flag("--check", args->check, "Check the given tool files or folders");
  app.add_option("paths", args->paths, "Tool definition files or folders")->required();
  app.add_option("--tolerance", args->tolerance_mm, "Largest marker misfit (mm) for two tools to coincide")
      ->check(CLI::PositiveNumber);
  app.add_flag("--json", args->json, "Print the report as JSON");
  return [args] { return RunTools(*args); };
});
