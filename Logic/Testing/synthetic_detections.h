// Synthetic detections: tool markers and loose spheres projected through a rig (CameraModel::Project)
// with Gaussian centre noise, facing-side culling, merging of overlapping images and random glints.
// Independent truth for the recognizer's tests, benchmarks and the recognition protocol; it does not
// render images (Logic/Simulation does).
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <random>
#include <vector>

#include "Detection/marker_observation.h"
#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"

namespace nir {

struct SyntheticScene {
  // One entry per configured tool; nullopt: the tool is not in the scene.
  std::vector<std::optional<Eigen::Isometry3d>> tracker_from_tool;
  std::vector<Eigen::Vector3d> loose_spheres;                 // tracker frame, mm
  std::vector<std::pair<int, int>> hidden;                    // (tool, marker) occluded in both views
};

struct SyntheticOptions {
  double noise_px = 0.05;          // 1-sigma Gaussian noise per centre coordinate
  double max_view_angle_deg = 85;  // a marker is seen when its tool's facing points within this angle
  double merge_distance_px = 0.0;  // images closer than this merge into a rejected blob; 0: from size
  int glints_per_view = 0;         // random spurious centres per view (not stereo-consistent)
  bool shuffle = true;             // detection order is not marker order
};

// Owner of each detection: tool >= 0 and marker, or tool = -1 for a loose sphere, -2 for a glint.
struct DetectionOwner {
  int tool = -1;
  int marker = -1;
};

struct SyntheticFrame {
  ViewDetections left, right;
  std::vector<DetectionOwner> left_owner, right_owner;
  // Per tool: how many of its markers were detected in both views (0 when not in the scene).
  std::vector<int> markers_seen_in_both;
  // The scene's poses (a copy of SyntheticScene::tracker_from_tool).
  std::vector<std::optional<Eigen::Isometry3d>> truth_tracker_from_tool;
};

SyntheticFrame MakeSyntheticFrame(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                                  const SyntheticScene& scene, const SyntheticOptions& options,
                                  std::mt19937& rng);

// A pose for `tool` at a random position in front of the rig (depth min_depth..max_depth mm, inside
// both images with a margin) with its facing direction within max_angle_deg of the direction to the
// rig's centre, spun randomly about it.
Eigen::Isometry3d RandomFacingPose(const StereoRig& rig, const ToolDefinition& tool, double min_depth_mm,
                                   double max_depth_mm, double max_angle_deg, std::mt19937& rng);

// True when every marker of the tool in that pose projects inside both images (margin in pixels).
bool ToolInBothImages(const StereoRig& rig, const ToolDefinition& tool,
                      const Eigen::Isometry3d& tracker_from_tool, double margin_px);

}  // namespace nir
