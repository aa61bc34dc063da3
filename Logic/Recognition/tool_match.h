// Recognition's result: which detection in each view is which marker of which tool.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace nir {

// The line of sight to a marker that only one camera shows, tracker (left camera) frame.
struct ViewRay {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();      // the camera's centre
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // unit, towards the marker
  double sigma_rad = 0.0;                                // angular 1-sigma of the detection
};

struct MarkerMatch {
  int left = -1;    // index into the left ViewDetections::markers, -1 if not seen
  int right = -1;   // index into the right ViewDetections::markers
  std::optional<Eigen::Vector3d> point;   // triangulated, tracker (left camera) frame, mm
  // First-order covariance of point, mm^2; zero when the recognizer does not estimate it.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  // Seen by one camera only (one of left/right set, no point): its ray.
  std::optional<ViewRay> ray;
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
