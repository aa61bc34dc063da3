// A simulated scene (JSON, docs/simulation.md): the rig, the tools and how they move, loose interfering
// spheres, specular glints, the sensor and rendering parameters, frame count, rate and seed.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Simulation/rig_motion.h"
#include "Simulation/scene_motion.h"
#include "Simulation/sensor_model.h"
#include "Simulation/sphere_renderer.h"

namespace nir {

// A malformed scene: the message names the file and the field, e.g.
// "scene.json: tools[1].motion.max_angle_deg: must be in [0, 89]".
class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SceneTool {
  ToolDefinition definition;
  std::shared_ptr<const SceneMotion> motion;
  double reflectance = 1.0;  // of its spheres, relative to new NDI spheres
};

struct SceneLooseSphere {
  double diameter_mm = 11.5;
  std::shared_ptr<const SceneMotion> motion;  // only the translation is used
};

struct SceneGlint {
  int tool = -1;                      // index into tools (glint moves with it), or -1: tracker frame
  Eigen::Vector3d start = Eigen::Vector3d::Zero(), end = Eigen::Vector3d::Zero();
  double width_mm = 1.5;
  double brightness = 1.5;            // peak / full well
};

struct Scene {
  std::string source;                 // file it came from, or "built-in default scene"
  StereoRig rig;
  std::vector<SceneTool> tools;
  std::vector<SceneLooseSphere> loose_spheres;
  std::vector<SceneGlint> glints;
  std::int64_t frames = 300;
  double frame_rate_hz = 30.0;
  std::uint64_t seed = 1;
  SensorParameters sensor;
  RenderParameters render;
  RigMotion rig_motion;               // the right camera's bumps and drift (rig_motion.h); rig is the start
};

// Relative paths (rig, tool definitions) are resolved against base_dir, then Resources/.
Scene ParseScene(const nlohmann::json& json, const std::string& base_dir, const std::string& source);
Scene LoadScene(const std::string& path);
// The built-in default scene: a stylus (ToolA) moving naturally, a reference tool (ToolB) nearly still,
// one loose sphere, a glint on the stylus's shaft. Same as Resources/Scenes/default.json.
const char* DefaultSceneJson();
Scene DefaultScene();

// Everything in the scene at one frame, in the tracker frame.
struct SceneState {
  std::vector<Eigen::Isometry3d> tracker_from_tool;   // per tool
  std::vector<RenderSphere> spheres;                  // tool markers (in order) then loose spheres
  std::vector<int> sphere_tool;                       // owning tool per sphere, -1 for loose
  std::vector<int> sphere_marker;                     // marker index in its tool, or loose index
  std::vector<RenderGlint> glints;
};
SceneState SceneStateAt(const Scene& scene, std::int64_t index);

// The right camera's true pose at frame `index` (the rig's, moved by rig_motion).
Eigen::Isometry3d TrueRightFromLeft(const Scene& scene, std::int64_t index);

// Midpoint of the two camera centres, tracker frame.
Eigen::Vector3d RigCentre(const StereoRig& rig);

}  // namespace nir
