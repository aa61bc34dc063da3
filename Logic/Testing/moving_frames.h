// Synthetic detections of tools in motion, for tracking-mode tests and `nirtrack bench`: each tool
// placed as in the recognition protocol (MakeTimingFrames), then moving at constant velocity along a
// random direction while turning about a random axis through its centroid, for a number of frames,
// then placed anew. Loose spheres stay where they are for a placement; glints are new every frame.
#pragma once

#include <cstdint>
#include <vector>

#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Testing/synthetic_detections.h"

namespace nir {

struct MotionOptions {
  int frames = 200;
  int frames_per_placement = 50;
  int tools_per_placement = 0;  // > 0: only this many tools, drawn at random, in each placement
  double rate_hz = 210.0;
  double speed_mm_per_s = 1000.0;
  double turn_deg_per_s = 180.0;
  int loose_spheres = 4;
  int glints_per_view = 0;
  double noise_px = 0.02;
  double min_depth_mm = 1200.0, max_depth_mm = 1800.0;
  double max_angle_deg = 50.0;
  std::uint32_t seed = 1;
};

std::vector<SyntheticFrame> MakeMovingFrames(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                                             const MotionOptions& options);

// One tool crossing the left image from beyond its left edge to beyond its right edge at depth_mm,
// facing the rig, at speed_mm_per_s (and the other tools held still where MakeTimingFrames puts them):
// it enters and leaves the view. Tool `crossing` moves; frames as long as the crossing takes.
std::vector<SyntheticFrame> MakeCrossingFrames(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                                               int crossing, const MotionOptions& options);

// The pose at time t of a body at `start` moving at `velocity` (mm/s, tracker frame) while turning at
// `turn` (rad/s about its axis, tracker frame) about the point `centre_tool` (tool frame).
Eigen::Isometry3d MovedPose(const Eigen::Isometry3d& start, const Eigen::Vector3d& centre_tool,
                            const Eigen::Vector3d& velocity, const Eigen::Vector3d& turn, double t);

}  // namespace nir
