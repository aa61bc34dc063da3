// nirtrack simulate: renders a scene (or the built-in default scene) into a sequence folder with rig.yml,
// tools/*.json and truth.jsonl (docs/interfaces.md, docs/simulation.md).
#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "Sequence/sequence_folder.h"
#include "Simulation/scene.h"
#include "Simulation/stereo_simulator.h"
#include "command_registry.h"

namespace {

namespace fs = std::filesystem;

struct SimulateArguments {
  std::string out;
  std::string scene;
  std::int64_t frames = -1;
  std::int64_t seed = -1;
  bool overwrite = false;
  bool json = false;
};

// Refuses to mix a new sequence into an old one; --overwrite removes only what simulate writes.
void PrepareOutput(const fs::path& out, bool overwrite) {
  const char* written[] = {"left", "right", "tools", "truth.jsonl", "timestamps.csv", "rig.yml", "scene.json",
                           "rig_moved.yml"};
  bool existing = false;
  for (const char* name : written) existing = existing || fs::exists(out / name);
  if (!existing) return;
  if (!overwrite)
    throw std::runtime_error(out.string() + " already holds a sequence (use --overwrite to replace it)");
  for (const char* name : written) fs::remove_all(out / name);
}

int RunSimulate(const SimulateArguments& args) {
  nlohmann::json scene_json;
  std::string base_dir, source;
  if (args.scene.empty()) {
    scene_json = nlohmann::json::parse(nir::DefaultSceneJson());
    source = "built-in default scene";
  } else {
    std::ifstream in(args.scene);
    if (!in) throw std::runtime_error(args.scene + ": cannot open scene file");
    try {
      scene_json = nlohmann::json::parse(in);
    } catch (const nlohmann::json::parse_error& e) {
      throw std::runtime_error(args.scene + ": not valid JSON (" + e.what() + ")");
    }
    base_dir = fs::path(args.scene).parent_path().string();
    source = args.scene;
  }
  if (args.frames >= 0 && scene_json.is_object()) scene_json["frames"] = args.frames;
  if (args.seed >= 0 && scene_json.is_object()) scene_json["seed"] = args.seed;
  nir::Scene scene = nir::ParseScene(scene_json, base_dir, source);
  if (scene.frames <= 0) throw std::runtime_error("frames must be > 0 to write a sequence");

  PrepareOutput(args.out, args.overwrite);
  nir::SequenceWriter writer(args.out);
  writer.WriteRig(scene.rig);
  std::vector<nir::ToolDefinition> tools;
  for (const auto& tool : scene.tools) tools.push_back(tool.definition);
  writer.WriteTools(tools);
  std::ofstream(fs::path(args.out) / "scene.json") << scene_json.dump(2) << "\n";

  nir::StereoSimulator simulator(scene);
  std::vector<std::int64_t> visible(scene.tools.size(), 0);
  const auto start = std::chrono::steady_clock::now();
  for (std::int64_t i = 0; i < scene.frames; ++i) {
    const nir::SimulatedFrame frame = simulator.Render(i);
    writer.Write(frame.frame);
    writer.AppendTruth(frame.truth);
    for (std::size_t t = 0; t < frame.truth.tools.size(); ++t) visible[t] += frame.truth.tools[t].visible;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!scene.rig_motion.empty()) {
    // The right camera as it was at the last frame (rig.yml stays the calibrated rig, as in the room).
    nir::StereoRig moved = scene.rig;
    moved.right_from_left = nir::TrueRightFromLeft(scene, scene.frames - 1);
    nir::SaveRig(moved, (fs::path(args.out) / "rig_moved.yml").string());
  }

  if (args.json) {
    nlohmann::json tools_json = nlohmann::json::object();
    for (std::size_t t = 0; t < scene.tools.size(); ++t) tools_json[scene.tools[t].definition.name] = visible[t];
    std::cout << nlohmann::json{{"out", args.out},
                                {"scene", source},
                                {"frames", scene.frames},
                                {"seed", scene.seed},
                                {"frames_visible", tools_json},
                                {"seconds", seconds}}
                     .dump()
              << "\n";
    return 0;
  }
  std::cout << fmt::format("wrote {} stereo frames of {} to {} ({:.1f} s, seed {})\n", scene.frames, source,
                           args.out, seconds, scene.seed);
  for (std::size_t t = 0; t < scene.tools.size(); ++t)
    std::cout << fmt::format("  {:<8} visible in {} of {} frames\n", scene.tools[t].definition.name, visible[t],
                             scene.frames);
  return 0;
}

}  // namespace

NIR_REGISTER_COMMAND(simulate, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<SimulateArguments>();
  app.description(
      "Render a simulated stereo sequence with ground truth (rig.yml, tools/, truth.jsonl); the "
      "built-in default scene when no --scene is given");
  app.add_option("--out", args->out, "Sequence folder to write")->required();
  app.add_option("--scene", args->scene, "Scene file (JSON, docs/simulation.md)");
  app.add_option("--frames", args->frames, "Number of frames (overrides the scene's \"frames\")")
      ->check(CLI::PositiveNumber);
  app.add_option("--seed", args->seed, "Random seed (overrides the scene's \"seed\")")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--overwrite", args->overwrite, "Replace a sequence already in --out");
  app.add_flag("--json", args->json, "Print a JSON summary");
  return [args] { return RunSimulate(*args); };
});
