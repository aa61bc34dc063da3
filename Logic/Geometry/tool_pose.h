// The value types that leave the pipeline: one tool's pose in one frame, and one tracked frame.
// Their JSON form is the tracking output of docs/interfaces.md (Sequence/tracking_jsonl.h).
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

namespace nir {

struct ToolPose {
  std::string name;
  bool visible = false;
  Eigen::Isometry3d tracker_from_tool = Eigen::Isometry3d::Identity();  // only meaningful if visible
  std::optional<Eigen::Vector3d> tip;                                   // tracker frame
  double fre_mm = 0.0;
  // Predicted RMS error of the tip (sqrt of the trace of its covariance, propagated from the markers'
  // triangulation errors), mm; 0 when unknown (no tip, or the recognizer gives no covariances).
  double tip_error_mm = 0.0;
  std::vector<std::optional<Eigen::Vector3d>> markers;                  // tracker frame, definition order
  // 5 for a tool with its markers on one axis (Geometry/axis_pose.h): tracker_from_tool's Z is that
  // axis and its roll follows AxisRotation's rule, not the tool; 6 otherwise.
  int dof = 6;
};

struct TrackedFrame {
  std::string frame;        // image name without extension
  double timestamp = 0.0;   // seconds
  std::vector<ToolPose> tools;            // every configured tool, in configuration order
  std::vector<Eigen::Vector3d> stray_markers;
};

}  // namespace nir
