// How scene objects move: each motion gives tracker_from_tool for every frame, deterministically from the
// scene seed. Types (docs/simulation.md): static, random_facing (the paper's recognition protocol: random
// placements facing the rig within an angle), cmm_steps (a coordinate-measuring machine stepping along an
// axis: static accuracy), smooth_random (dynamic accuracy), pivot (rotation about a fixed tip: pivot
// calibration data), keyframes (free scripted trajectories; position lerp, rotation slerp).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace nir {

class SceneMotion {
 public:
  virtual ~SceneMotion() = default;
  // Pose at frame `index`, time `time_s` (= index / frame rate). `seed` identifies the object.
  virtual Eigen::Isometry3d PoseAt(std::int64_t index, double time_s, std::uint64_t seed) const = 0;
};

struct MotionContext {
  Eigen::Vector3d rig_centre = Eigen::Vector3d(215, 0, 0);  // midpoint of the two camera centres
  Eigen::Vector3d tool_facing = Eigen::Vector3d::UnitZ();   // tool frame: side the markers face
  std::optional<Eigen::Vector3d> tool_tip;                  // tool frame (tip-based poses need it)
};

// Throws std::invalid_argument naming the field (prefixed by `where`, e.g. "tools[0].motion.type").
std::shared_ptr<const SceneMotion> ParseMotion(const nlohmann::json& json, const std::string& where,
                                               const MotionContext& context);

// Rotation (tracker_from_tool) that turns the tool's `tool_facing` axis to `facing_tracker`, with the
// tool's y axis (the paper's tools: toward the tip) as close as possible to the tracker's +y (down in the
// image), then rolled by `roll_rad` about the facing direction.
Eigen::Matrix3d FacingRotation(const Eigen::Vector3d& facing_tracker, const Eigen::Vector3d& tool_facing,
                               double roll_rad);
// Uniformly distributed direction within `max_angle_rad` of `axis`.
Eigen::Vector3d RandomDirectionInCone(const Eigen::Vector3d& axis, double max_angle_rad, std::uint64_t& state);
double UniformRandom(std::uint64_t& state);  // [0, 1)

}  // namespace nir
