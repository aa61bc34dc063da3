// Random tool placements (see pose_sampling.h). Directions uniform in a cone, distances uniform.
#include "Evaluation/pose_sampling.h"

#include <cmath>

#include "Simulation/scene.h"
#include "Simulation/scene_motion.h"

namespace nir {
namespace {
constexpr double kDegree = M_PI / 180.0;
}

Eigen::Vector3d MarkerCentroid(const ToolDefinition& tool) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& m : tool.markers) sum += m;
  return sum / static_cast<double>(tool.markers.size());
}

Eigen::Vector3d RigViewingAxis(const StereoRig& rig) {
  const Eigen::Vector3d right_axis = rig.left_from_right().linear() * Eigen::Vector3d::UnitZ();
  return (Eigen::Vector3d::UnitZ() + right_axis).normalized();
}

bool ToolAndTipInBothImages(const StereoRig& rig, const ToolDefinition& tool,
                      const Eigen::Isometry3d& tracker_from_tool, double margin_px) {
  std::vector<Eigen::Vector3d> points = tool.markers;
  if (tool.tip) points.push_back(*tool.tip);
  for (const auto& p : points) {
    const Eigen::Vector3d left = tracker_from_tool * p;
    const Eigen::Vector3d right = rig.right_from_left * left;
    const auto pl = rig.left.Project(left, margin_px);
    const auto pr = rig.right.Project(right, margin_px);
    if (!pl || !pr) return false;
  }
  return true;
}

Eigen::Isometry3d FacingPoseAt(const StereoRig& rig, const ToolDefinition& tool,
                               const Eigen::Vector3d& centroid, const PlacementLimits& limits,
                               std::uint64_t& rng) {
  const Eigen::Vector3d to_rig = (RigCentre(rig) - centroid).normalized();
  const Eigen::Vector3d facing = RandomDirectionInCone(to_rig, limits.max_facing_angle_deg * kDegree, rng);
  const double roll = (2.0 * UniformRandom(rng) - 1.0) * limits.max_roll_deg * kDegree;
  const Eigen::Vector3d tool_facing = tool.facing.value_or(Eigen::Vector3d::UnitZ());
  Eigen::Isometry3d tracker_from_tool = Eigen::Isometry3d::Identity();
  tracker_from_tool.linear() = FacingRotation(facing, tool_facing, roll);
  tracker_from_tool.translation() = centroid - tracker_from_tool.linear() * MarkerCentroid(tool);
  return tracker_from_tool;
}

std::optional<Eigen::Isometry3d> SampleToolPlacement(const StereoRig& rig, const ToolDefinition& tool,
                                                     const PlacementLimits& limits, std::uint64_t& rng,
                                                     const std::vector<Eigen::Vector3d>& avoid,
                                                     double min_separation_mm) {
  const Eigen::Vector3d axis = RigViewingAxis(rig);
  const Eigen::Vector3d centre = RigCentre(rig);
  for (int attempt = 0; attempt < 2000; ++attempt) {
    const Eigen::Vector3d direction = RandomDirectionInCone(axis, limits.max_off_axis_deg * kDegree, rng);
    const double distance = limits.min_distance_mm +
                            UniformRandom(rng) * (limits.max_distance_mm - limits.min_distance_mm);
    const Eigen::Vector3d centroid = centre + distance * direction;
    bool too_close = false;
    for (const auto& other : avoid) too_close = too_close || (other - centroid).norm() < min_separation_mm;
    if (too_close) continue;
    const Eigen::Isometry3d tracker_from_tool = FacingPoseAt(rig, tool, centroid, limits, rng);
    if (ToolAndTipInBothImages(rig, tool, tracker_from_tool, limits.margin_px)) return tracker_from_tool;
  }
  return std::nullopt;
}

}  // namespace nir
