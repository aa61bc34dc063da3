// Recognition's result: which detection in each view is which marker of which tool.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace nir {

struct MarkerMatch {
  int left = -1;    // index into the left ViewDetections::markers, -1 if not seen
  int right = -1;   // index into the right ViewDetections::markers
  std::optional<Eigen::Vector3d> point;   // triangulated, tracker (left camera) frame, mm
  // First-order covariance of point, mm^2; zero when the recognizer does not estimate it.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
};

struct ToolMatch {
  int tool = -1;                       // index into the configured tools
  std::vector<MarkerMatch> markers;    // one per tool marker, definition order
};

struct FrameMatches {
  std::vector<ToolMatch> tools;                 // only tools found; at most one per tool
  std::vector<Eigen::Vector3d> stray_markers;   // triangulated points belonging to no tool
};

}  // namespace nir
