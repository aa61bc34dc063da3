// Scene files (docs/simulation.md): parsing with nlohmann-json, strict (unknown keys are errors, so typos
// are caught), every error naming the field.
#include "Simulation/scene.h"

#include <filesystem>
#include <fstream>
#include <set>

namespace nir {
namespace fs = std::filesystem;
namespace {

using nlohmann::json;

[[noreturn]] void Fail(const std::string& where, const std::string& what) {
  throw std::invalid_argument(where + ": " + what);
}

void CheckKeys(const json& object, const std::string& where, std::initializer_list<const char*> allowed) {
  for (const auto& item : object.items()) {
    bool ok = false;
    for (const char* key : allowed) ok = ok || item.key() == key;
    if (!ok) Fail(where.empty() ? item.key() : where + "." + item.key(), "unknown key");
  }
}

std::string Join(const std::string& where, const std::string& key) { return where.empty() ? key : where + "." + key; }

double Number(const json& object, const char* key, const std::string& where, double fallback, double min,
              double max) {
  auto it = object.find(key);
  if (it == object.end()) return fallback;
  if (!it->is_number()) Fail(Join(where, key), "expected a number");
  const double value = it->get<double>();
  if (!std::isfinite(value) || value < min || value > max)
    Fail(Join(where, key), "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  return value;
}

Eigen::Vector3d Vector(const json& object, const char* key, const std::string& where) {
  auto it = object.find(key);
  if (it == object.end()) Fail(Join(where, key), "missing");
  if (!it->is_array() || it->size() != 3) Fail(Join(where, key), "expected [x, y, z]");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    if (!(*it)[i].is_number()) Fail(Join(where, key), "expected numbers");
    v[i] = (*it)[i].get<double>();
  }
  return v;
}

// A file named in the scene: relative to the scene's folder, then to Resources/<kind>/.
std::optional<std::string> FindFile(const std::string& name, const std::string& base_dir, const char* kind) {
  const fs::path path(name);
  std::vector<fs::path> candidates;
  if (path.is_absolute()) {
    candidates = {path};
  } else {
    candidates = {base_dir.empty() ? path : fs::path(base_dir) / path,
                  fs::path(NIR_RESOURCES_DIR) / kind / path,
                  fs::path(NIR_RESOURCES_DIR) / kind / (name + ".json"),
                  fs::path(NIR_RESOURCES_DIR) / kind / (name + ".yml")};
  }
  for (const fs::path& candidate : candidates)
    if (fs::is_regular_file(candidate)) return candidate.string();
  return std::nullopt;
}

ToolDefinition ParseToolReference(const json& value, const std::string& where, const std::string& base_dir) {
  if (value.is_object()) {
    try {
      return ParseToolDefinition(value, where);
    } catch (const std::exception& e) {
      Fail(where, e.what());
    }
  }
  if (!value.is_string()) Fail(where, "expected a tool file name or an inline tool definition");
  const std::string name = value.get<std::string>();
  if (auto path = FindFile(name, base_dir, "Tools")) return LoadToolDefinition(*path);
  if (name == "ToolA" || name == "ToolB" || name == "ToolC") return PaperTool(name.back());
  Fail(where, "tool definition '" + name + "' not found (relative to the scene or in Resources/Tools)");
}

}  // namespace

Eigen::Vector3d RigCentre(const StereoRig& rig) {
  return 0.5 * (Eigen::Vector3d::Zero() + rig.left_from_right().translation());
}

Scene ParseScene(const json& root, const std::string& base_dir, const std::string& source) {
  Scene scene;
  scene.source = source;
  try {
    if (!root.is_object()) Fail("scene", "expected a JSON object");
    CheckKeys(root, "", {"description", "rig", "tools", "loose_spheres", "glints", "frames", "frame_rate_hz",
                         "seed", "sensor", "render"});
    scene.rig = PaperRig();
    if (auto it = root.find("rig"); it != root.end()) {
      if (!it->is_string()) Fail("rig", "expected \"paper\" or a rig file name");
      const std::string name = it->get<std::string>();
      if (name != "paper") {
        auto path = FindFile(name, base_dir, "Rigs");
        if (!path) Fail("rig", "rig file '" + name + "' not found");
        try {
          scene.rig = LoadRig(*path);
        } catch (const std::exception& e) {
          Fail("rig", e.what());
        }
      }
    }
    scene.frames = static_cast<std::int64_t>(Number(root, "frames", "", 300, 0, 1e9));
    if (root.contains("frames") && !root["frames"].is_number_integer()) Fail("frames", "expected an integer");
    scene.frame_rate_hz = Number(root, "frame_rate_hz", "", 30.0, 1e-3, 1e4);
    if (auto it = root.find("seed"); it != root.end()) {
      if (!it->is_number_integer() || (!it->is_number_unsigned() && it->get<std::int64_t>() < 0))
        Fail("seed", "expected a non-negative integer");
      scene.seed = it->get<std::uint64_t>();
    }
    if (auto it = root.find("sensor"); it != root.end()) scene.sensor = ParseSensorParameters(*it, "sensor");
    if (auto it = root.find("render"); it != root.end()) scene.render = ParseRenderParameters(*it, "render");

    const Eigen::Vector3d rig_centre = RigCentre(scene.rig);
    auto tools = root.find("tools");
    if (tools != root.end()) {
      if (!tools->is_array()) Fail("tools", "expected an array");
      std::set<std::string> names;
      for (std::size_t i = 0; i < tools->size(); ++i) {
        const std::string where = "tools[" + std::to_string(i) + "]";
        const json& item = (*tools)[i];
        if (!item.is_object()) Fail(where, "expected an object");
        CheckKeys(item, where, {"definition", "motion", "reflectance"});
        if (!item.contains("definition")) Fail(where + ".definition", "missing");
        if (!item.contains("motion")) Fail(where + ".motion", "missing");
        SceneTool tool;
        tool.definition = ParseToolReference(item["definition"], where + ".definition", base_dir);
        if (!names.insert(tool.definition.name).second)
          Fail(where + ".definition", "tool '" + tool.definition.name + "' appears twice");
        MotionContext context;
        context.rig_centre = rig_centre;
        // A 5-DOF tool (markers on its Z axis) is turned with a side of its line toward the rig.
        context.tool_facing = tool.definition.dof == 5 ? Eigen::Vector3d::UnitX()
                                                       : tool.definition.facing.value_or(Eigen::Vector3d::UnitZ());
        context.tool_tip = tool.definition.tip;
        tool.motion = ParseMotion(item["motion"], where + ".motion", context);
        tool.reflectance = Number(item, "reflectance", where, 1.0, 0.0, 10.0);
        scene.tools.push_back(tool);
      }
    }
    if (auto it = root.find("loose_spheres"); it != root.end()) {
      if (!it->is_array()) Fail("loose_spheres", "expected an array");
      for (std::size_t i = 0; i < it->size(); ++i) {
        const std::string where = "loose_spheres[" + std::to_string(i) + "]";
        const json& item = (*it)[i];
        if (!item.is_object()) Fail(where, "expected an object");
        CheckKeys(item, where, {"position", "motion", "diameter_mm"});
        SceneLooseSphere sphere;
        sphere.diameter_mm = Number(item, "diameter_mm", where, 11.5, 1.0, 100.0);
        MotionContext context;
        context.rig_centre = rig_centre;
        if (item.contains("position") == item.contains("motion"))
          Fail(where, "give exactly one of \"position\" and \"motion\"");
        if (item.contains("position"))
          sphere.motion = ParseMotion(json{{"type", "static"}, {"position", item["position"]}}, where, context);
        else
          sphere.motion = ParseMotion(item["motion"], where + ".motion", context);
        scene.loose_spheres.push_back(sphere);
      }
    }
    if (auto it = root.find("glints"); it != root.end()) {
      if (!it->is_array()) Fail("glints", "expected an array");
      for (std::size_t i = 0; i < it->size(); ++i) {
        const std::string where = "glints[" + std::to_string(i) + "]";
        const json& item = (*it)[i];
        if (!item.is_object()) Fail(where, "expected an object");
        CheckKeys(item, where, {"tool", "start", "end", "width_mm", "brightness"});
        SceneGlint glint;
        if (auto tool = item.find("tool"); tool != item.end()) {
          if (!tool->is_string()) Fail(where + ".tool", "expected a tool name");
          for (std::size_t t = 0; t < scene.tools.size(); ++t)
            if (scene.tools[t].definition.name == tool->get<std::string>()) glint.tool = static_cast<int>(t);
          if (glint.tool < 0) Fail(where + ".tool", "no tool named '" + tool->get<std::string>() + "' in the scene");
        }
        glint.start = Vector(item, "start", where);
        glint.end = Vector(item, "end", where);
        glint.width_mm = Number(item, "width_mm", where, 1.5, 0.05, 50.0);
        glint.brightness = Number(item, "brightness", where, 1.5, 0.0, 100.0);
        scene.glints.push_back(glint);
      }
    }
  } catch (const std::invalid_argument& e) {
    throw SceneError(source + ": " + e.what());
  } catch (const SceneError&) {
    throw;
  } catch (const std::exception& e) {
    throw SceneError(source + ": " + e.what());
  }
  return scene;
}

Scene LoadScene(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw SceneError(path + ": cannot open scene file");
  json root;
  try {
    root = json::parse(in);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers beyond double
    throw SceneError(path + ": not valid JSON (" + e.what() + ")");
  }
  return ParseScene(root, fs::path(path).parent_path().string(), path);
}

const char* DefaultSceneJson() {
  return R"JSON({
  "description": "Built-in default scene: a stylus (ToolA) moving naturally, a reference tool (ToolB) nearly still, one loose sphere, a glint on the stylus shaft.",
  "rig": "paper",
  "frames": 300,
  "frame_rate_hz": 30,
  "seed": 1,
  "tools": [
    {"definition": "ToolA",
     "motion": {"type": "smooth_random", "centre": [215, 20, 1400], "extent": [260, 160, 300],
                "max_angle_deg": 25, "roll_deg": 30, "period_s": 8}},
    {"definition": "ToolB",
     "motion": {"type": "smooth_random", "centre": [60, -150, 1550], "extent": [20, 20, 20],
                "max_angle_deg": 6, "roll_deg": 5, "period_s": 20}}
  ],
  "loose_spheres": [{"position": [380, 170, 1500]}],
  "glints": [{"tool": "ToolA", "start": [0, 120, -10], "end": [2, 150, -11], "width_mm": 1.5, "brightness": 1.5}]
})JSON";
}

Scene DefaultScene() { return ParseScene(json::parse(DefaultSceneJson()), "", "built-in default scene"); }

SceneState SceneStateAt(const Scene& scene, std::int64_t index) {
  SceneState state;
  const double time = static_cast<double>(index) / scene.frame_rate_hz;
  for (std::size_t t = 0; t < scene.tools.size(); ++t) {
    const SceneTool& tool = scene.tools[t];
    const Eigen::Isometry3d tracker_from_tool = tool.motion->PoseAt(index, time, MixSeed(scene.seed, 1000 + t));
    state.tracker_from_tool.push_back(tracker_from_tool);
    const Eigen::Vector3d facing =
        tracker_from_tool.linear() * tool.definition.facing.value_or(Eigen::Vector3d::UnitZ()).normalized();
    for (std::size_t m = 0; m < tool.definition.markers.size(); ++m) {
      RenderSphere sphere;
      sphere.centre = tracker_from_tool * tool.definition.markers[m];
      sphere.radius_mm = 0.5 * tool.definition.marker_diameter_mm;
      if (tool.definition.facing) sphere.facing = facing;
      sphere.reflectance = tool.reflectance;
      state.spheres.push_back(sphere);
      state.sphere_tool.push_back(static_cast<int>(t));
      state.sphere_marker.push_back(static_cast<int>(m));
    }
  }
  for (std::size_t s = 0; s < scene.loose_spheres.size(); ++s) {
    const SceneLooseSphere& loose = scene.loose_spheres[s];
    RenderSphere sphere;
    sphere.centre = loose.motion->PoseAt(index, time, MixSeed(scene.seed, 2000 + s)).translation();
    sphere.radius_mm = 0.5 * loose.diameter_mm;
    state.spheres.push_back(sphere);
    state.sphere_tool.push_back(-1);
    state.sphere_marker.push_back(static_cast<int>(s));
  }
  for (std::size_t g = 0; g < scene.glints.size(); ++g) {
    const SceneGlint& glint = scene.glints[g];
    const Eigen::Isometry3d frame =
        glint.tool >= 0 ? state.tracker_from_tool[glint.tool] : Eigen::Isometry3d::Identity();
    RenderGlint render;
    render.start = frame * glint.start;
    render.end = frame * glint.end;
    render.width_mm = glint.width_mm;
    render.peak_fraction = glint.brightness;
    render.shape_seed = MixSeed(scene.seed, 3000 + g);
    state.glints.push_back(render);
  }
  return state;
}

}  // namespace nir
