// Shared helpers for the recognition tests: poses facing the paper rig, and checks against the
// synthetic truth (which detection came from which marker).
#pragma once

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Testing/synthetic_detections.h"
#include "Recognition/tool_match.h"

namespace nir::testing {

// Tool frame z (the paper tools' facing side) toward the cameras: a half turn about x, then tilts.
inline Eigen::Isometry3d FacingPose(const Eigen::Vector3d& origin, double spin_deg = 0.0,
                                    double tilt_x_deg = 0.0, double tilt_y_deg = 0.0) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(tilt_x_deg * M_PI / 180, Eigen::Vector3d::UnitX()) *
                   Eigen::AngleAxisd(tilt_y_deg * M_PI / 180, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
                   Eigen::AngleAxisd(spin_deg * M_PI / 180, Eigen::Vector3d::UnitZ()))
                      .toRotationMatrix();
  pose.translation() = origin;
  return pose;
}

// The same rigid body turned over: a half turn about the tool's own y axis.
inline Eigen::Isometry3d TurnedOver(const Eigen::Isometry3d& pose) {
  Eigen::Isometry3d flip = Eigen::Isometry3d::Identity();
  flip.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return pose * flip;
}

inline const ToolMatch* FindMatch(const FrameMatches& matches, int tool) {
  for (const auto& m : matches.tools)
    if (m.tool == tool) return &m;
  return nullptr;
}

// Every matched marker's detections (in both views, or in the one view of a marker seen by one camera
// only) come from that marker of `truth_tool` (through `permutation`: reported marker i is truth marker
// permutation[i]); returns the number of markers matched in both views.
inline int CheckAgainstTruth(const ToolMatch& match, const SyntheticFrame& frame, int truth_tool,
                             const std::vector<int>& permutation = {}) {
  int count = 0;
  for (std::size_t i = 0; i < match.markers.size(); ++i) {
    const MarkerMatch& m = match.markers[i];
    const int expected = permutation.empty() ? static_cast<int>(i) : permutation[i];
    if (m.left >= 0) {
      EXPECT_EQ(frame.left_owner[m.left].tool, truth_tool) << "marker " << i;
      EXPECT_EQ(frame.left_owner[m.left].marker, expected) << "marker " << i;
    }
    if (m.right >= 0) {
      EXPECT_EQ(frame.right_owner[m.right].tool, truth_tool) << "marker " << i;
      EXPECT_EQ(frame.right_owner[m.right].marker, expected) << "marker " << i;
    }
    EXPECT_EQ(m.point.has_value(), m.left >= 0 && m.right >= 0) << "marker " << i;
    EXPECT_EQ(m.ray.has_value(), (m.left >= 0) != (m.right >= 0)) << "marker " << i;
    count += m.point.has_value();
  }
  return count;
}

// Takes `marker` of `tool` out of one view (0 left, 1 right) and leaves a rejected region where it
// was, as the detector reports a sphere merged with a glint there.
inline void MergeWithAGlint(int view, int tool, int marker, SyntheticFrame* frame) {
  ViewDetections& detections = view == 0 ? frame->left : frame->right;
  std::vector<DetectionOwner>& owners = view == 0 ? frame->left_owner : frame->right_owner;
  for (std::size_t d = 0; d < owners.size(); ++d)
    if (owners[d].tool == tool && owners[d].marker == marker) {
      RejectedRegion region;
      region.pixel = detections.markers[d].pixel;
      region.bounding_box = cv::Rect(static_cast<int>(region.pixel.x()) - 10, static_cast<int>(region.pixel.y()) - 4, 20, 8);
      region.reason = RejectReason::kNotRound;
      detections.rejected.push_back(region);
      detections.markers.erase(detections.markers.begin() + d);
      owners.erase(owners.begin() + d);
      return;
    }
  FAIL() << "marker " << marker << " of tool " << tool << " not detected in view " << view;
}

}  // namespace nir::testing
