// nirtrack tools --check F...: validates tool definitions and reports which tools a tracker can tell
// apart (docs/interfaces.md). Exit 0 when every file is valid and every tool is identifiable (by its
// geometry, or by its facing side); 1 on an invalid file; 3 when some tools cannot be told apart.
// nirtrack tools --import F --out tool.json [--name N] [F...]: converts an NDI .rom or Atracsys geometry
// .ini into a tool definition, then checks it together with the other tools given (as --check does).
// --check also reads .rom and .ini files directly.
// nirtrack tools --learn --out NAME.json [--input SEQ | --cameras L,R | --simulate --scene S] [known F...]:
// a new tool from the markers no known tool explains (command_tools_learn.cc), with its tip by pivoting
// (--pivot, --pivot-input SEQ, --pivot-scene S) and the progress as JSON Lines (--json).
#include <fmt/format.h>

#include <cctype>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include <filesystem>

#include "Geometry/atracsys_geometry.h"
#include "Geometry/ndi_rom.h"
#include "Geometry/tool_symmetry.h"
#include "command_registry.h"
#include "tools_learn.h"

namespace {

struct ToolsArguments {
  std::vector<std::string> paths;
  bool check = false;
  std::string import;
  std::string out;
  std::string name;
  double tolerance_mm = 0.5;
  bool json = false;
  bool learn = false;
  nirtrack::LearnArguments learning;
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

std::string Extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// A tool from another vendor's file: NDI .rom or Atracsys .ini. name: empty for the file's own (NDI:
// the part number; Atracsys: from the file name, AtracsysToolName).
nir::ToolDefinition ImportTool(const std::string& path, const std::string& name) {
  const std::string ext = Extension(path);
  if (ext == ".rom") return nir::NdiRomToTool(nir::LoadNdiRom(path), name, path);
  if (ext == ".ini") {
    const nir::AtracsysGeometry geometry = nir::LoadAtracsysGeometry(path);
    const std::string tool_name = name.empty() ? nir::AtracsysToolName(path, geometry.tip.has_value()) : name;
    return nir::AtracsysGeometryToTool(geometry, tool_name, path);
  }
  throw nir::ToolFileError(path, "not a tool file this program imports (NDI .rom, Atracsys .ini)");
}

std::vector<nir::ToolDefinition> LoadAnyTools(const std::vector<std::string>& paths) {
  std::vector<std::string> json_paths;
  std::vector<nir::ToolDefinition> tools;
  for (const auto& path : paths) {
    const std::string ext = Extension(path);
    if (ext == ".rom" || ext == ".ini") {
      tools.push_back(ImportTool(path, ""));
      tools.back().source_path = path;
    } else {
      for (auto& tool : nir::LoadToolDefinitions({path})) tools.push_back(tool);
    }
  }
  for (std::size_t a = 0; a < tools.size(); ++a)
    for (std::size_t b = a + 1; b < tools.size(); ++b)
      if (tools[a].name == tools[b].name)
        throw nir::ToolFileError(tools[b].source_path, "tool name \"" + tools[b].name + "\" is used twice");
  return tools;
}

int RunTools(const ToolsArguments& args) {
  if (args.learn) {
    if (args.check || !args.import.empty()) throw std::invalid_argument("--learn goes without --check and --import");
    nirtrack::LearnArguments learning = args.learning;
    learning.out = args.out;
    learning.name = args.name;
    learning.known = args.paths;
    learning.tolerance_mm = args.tolerance_mm;
    learning.json = args.json;
    return nirtrack::RunToolLearning(learning);
  }
  if (!args.check && args.import.empty()) throw std::invalid_argument("nothing to do: use --check F... or --import F --out tool.json");
  if (args.check && args.paths.empty()) throw std::invalid_argument("--check needs tool files or folders");
  std::vector<nir::ToolDefinition> tools;
  if (!args.import.empty()) {
    if (args.out.empty()) throw std::invalid_argument("--import needs --out tool.json");
    nir::ToolDefinition imported = ImportTool(args.import, args.name);
    nir::SaveToolDefinition(imported, args.out);
    imported.source_path = args.out;
    // What was written reads back as a tool definition of this project.
    tools.push_back(nir::LoadToolDefinition(args.out));
    std::cerr << fmt::format("imported {} -> {} ({} markers{}{}{}, at least {} visible)\n", args.import, args.out,
                             imported.markers.size(), imported.dof == 5 ? " on one axis (5-DOF)" : "",
                             imported.tip ? ", tip" : "", imported.facing ? ", facing side" : "",
                             imported.min_visible_markers);
  }
  for (auto& tool : LoadAnyTools(args.paths)) tools.push_back(tool);
  for (std::size_t b = 1; b < tools.size(); ++b)
    if (tools[b].name == tools[0].name && !args.import.empty())
      throw nir::ToolFileError(tools[b].source_path, "tool name \"" + tools[b].name + "\" is used twice (give --name)");
  const nir::ToolSetReport report = nir::CheckToolSet(tools, args.tolerance_mm);
  bool ambiguous = false;
  for (const auto& c : report.coincidences) ambiguous = ambiguous || !c.facing_distinguishes;
  for (const auto& c : report.self_symmetries) ambiguous = ambiguous || !c.facing_distinguishes;

  if (args.json) {
    nlohmann::json out;
    out["tools"] = nlohmann::json::array();
    for (const auto& t : tools) {
      out["tools"].push_back({{"name", t.name}, {"file", t.source_path}, {"markers", t.markers.size()},
                              {"has_tip", t.tip.has_value()}, {"min_visible_markers", t.min_visible_markers},
                              {"dof", t.dof}});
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
    std::cout << fmt::format("{:<12} {} markers{}{}  ok  ({})\n", t.name, t.markers.size(), t.tip ? ", tip" : "",
                             t.dof == 5 ? ", 5-DOF" : "", t.source_path);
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
  app.add_flag("--check", args->check, "Check the given tool files or folders (.json; .rom and .ini imported)");
  app.add_option("--import", args->import, "Import an NDI .rom or Atracsys geometry .ini file (then checked)")
      ->check(CLI::ExistingFile);
  app.add_option("--out", args->out, "With --import: the tool definition (.json) to write");
  app.add_option("--name", args->name, "With --import: the tool's name (default: NDI part number, .ini file name)");
  app.add_option("paths", args->paths, "Tool definition files or folders (checked, with the imported tool)");
  app.add_option("--tolerance", args->tolerance_mm, "Largest marker misfit (mm) for two tools to coincide")
      ->check(CLI::PositiveNumber);
  app.add_flag("--json", args->json, "Print the report as JSON");
  nirtrack::LearnArguments& l = args->learning;
  app.add_flag("--learn", args->learn,
               "Learn a new tool shown to the cameras (--out NAME.json; known tools as paths; docs/tools.md)");
  app.add_option("--input", l.input, "With --learn: a recorded sequence folder");
  app.add_option("--cameras", l.cameras, "With --learn: LEFT_ID,RIGHT_ID of two Aravis cameras (needs --rig)");
  app.add_flag("--simulate", l.simulate, "With --learn: the simulated scene (--scene)");
  app.add_option("--scene", l.scene, "With --learn --simulate: the scene JSON");
  app.add_option("--rig", l.rig, "With --learn: the rig file (default: the sequence's or scene's)");
  app.add_option("--target-uncertainty", l.target_uncertainty_mm,
                 "With --learn: stop when every marker's uncertainty is at most this, mm")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--time-limit", l.time_limit_s, "With --learn: stop after this many seconds of frames (0: none)")
      ->capture_default_str();
  app.add_option("--max-frames", l.max_frames, "With --learn: stop after this many frames (0: none)")->capture_default_str();
  app.add_option("--min-rotation", l.min_rotation_deg,
                 "With --learn: the views must turn by at least this from the first, degrees")
      ->capture_default_str();
  app.add_flag("--pivot", l.pivot,
               "With --learn: then the tip by pivoting the tool in a divot, from the frames after the learning stopped");
  app.add_option("--pivot-input", l.pivot_input, "With --learn: the tip by pivoting, from this recorded sequence");
  app.add_option("--pivot-scene", l.pivot_scene, "With --learn: the tip by pivoting, from this simulated scene");
  app.add_option("--pivot-time", l.pivot_time_s, "With --learn: seconds of pivot frames (0: to the source's end)")
      ->capture_default_str();
  app.add_option("--pivot-min-poses", l.pivot_options.min_poses, "With --learn: fewest pivot poses accepted")
      ->capture_default_str();
  app.add_option("--pivot-max-error", l.pivot_options.max_error_mm,
                 "With --learn: refuse a mean tip-to-pivot distance above this, mm (negative: no limit)")
      ->capture_default_str();
  return [args] { return RunTools(*args); };
});
