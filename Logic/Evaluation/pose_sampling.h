// Tool placements for the experiments: a tool facing the rig within a cone (the paper's "placed at
// random" and "random poses"), at a distance range from the rig centre, wholly inside both images.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <vector>

#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"

namespace nir {

struct PlacementLimits {
  double min_distance_mm = 1200.0;  // marker centroid from the rig centre
  double max_distance_mm = 1800.0;
  double max_facing_angle_deg = 50.0;  // plate normal from the line to the rig centre
  double max_roll_deg = 45.0;          // about the facing direction, from "tip down"
  double max_off_axis_deg = 14.0;      // direction of the centroid from the rig's viewing axis
  double margin_px = 25.0;             // every marker (and the tip) this far inside both images
};

// Unit viewing axis of the rig: mean of the two cameras' optical axes, tracker frame.
Eigen::Vector3d RigViewingAxis(const StereoRig& rig);

// True if every marker centre and the tip (if any) of `tool` at `tracker_from_tool` projects inside
// both images at least margin_px from the border.
bool ToolAndTipInBothImages(const StereoRig& rig, const ToolDefinition& tool,
                      const Eigen::Isometry3d& tracker_from_tool, double margin_px);

// Orientation facing the rig centre from `centroid`, tilted by up to max_facing_angle_deg at random and
// rolled by up to max_roll_deg, then placed so that the markers' centroid is at `centroid`.
Eigen::Isometry3d FacingPoseAt(const StereoRig& rig, const ToolDefinition& tool,
                               const Eigen::Vector3d& centroid, const PlacementLimits& limits,
                               std::uint64_t& rng);

// A random placement within the limits; nullopt after many rejections (limits the rig cannot see).
// `avoid`: marker centroids of tools already placed, kept at least `min_separation_mm` away.
std::optional<Eigen::Isometry3d> SampleToolPlacement(const StereoRig& rig, const ToolDefinition& tool,
                                                     const PlacementLimits& limits, std::uint64_t& rng,
                                                     const std::vector<Eigen::Vector3d>& avoid = {},
                                                     double min_separation_mm = 0.0);

Eigen::Vector3d MarkerCentroid(const ToolDefinition& tool);

}  // namespace nir
