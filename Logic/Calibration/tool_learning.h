// Learning a new tool from the tracker's own measurements: the user shows an unknown rigid marker
// constellation to the cameras, moving and turning it, while nothing else unexplained is in view.
// Per frame, the unexplained (stray) triangulated markers are offered; frames with the usual marker
// count are put in correspondence with the first such frame by their inter-marker distances (the
// permutation that best preserves every distance, which also tests that the markers move rigidly),
// and the marker positions in a tool frame are estimated jointly over every frame by generalized
// Procrustes analysis (Gower, "Generalized Procrustes analysis", Psychometrika 40, 1975: alternate the
// per-frame rigid fits, Arun et al. 1987, with the mean of the markers carried into the tool frame),
// with each marker's uncertainty the standard error of that mean.
//
// Learned tool frame (docs/tools.md): origin at the markers' centroid; X along the direction of
// largest marker spread, Z along the smallest (the normal of a flat tool), Y = Z x X; Z points to the
// side the cameras saw the tool from, and X toward the marker farthest along it. Markers in the order
// of the first frame used. Markers on one line (within kCollinearToleranceMm) give a 5-DOF tool
// ("dof": 5, Geometry/axis_pose.h): the same alternation with each view's axis fit, the markers'
// positions along the axis estimated; origin at their centroid, every marker on Z, Z toward the
// marker farthest from the centroid; no facing.
#pragma once

#include <Eigen/Geometry>
#include <stdexcept>
#include <string>
#include <vector>

#include "Calibration/pivot_calibration.h"
#include "Geometry/tool_definition.h"

namespace nir {

struct ToolLearningOptions {
  // A frame whose inter-marker distances differ from the first frame's by more than this (under the
  // best correspondence) is not the same rigid constellation.
  double rigid_tolerance_mm = 1.5;
  // The largest rotation of a view from the first must reach this.
  double min_rotation_deg = 20.0;
  // Done() when every marker's uncertainty is at or below this (and the other conditions hold).
  double target_uncertainty_mm = 0.02;
  int min_views = 30;
  // More than this share of frames with the usual count failing the distance test: not rigid.
  double max_non_rigid_share = 0.5;
};

struct ToolLearningProgress {
  int frames = 0;            // offered
  int markers_seen = 0;      // unexplained markers in the last frame offered
  int marker_count = 0;      // the usual count (most frequent of at least 3), 0 before any
  int views = 0;             // frames used in the fit
  int non_rigid = 0;         // frames with the usual count that failed the distance test
  double rotation_spread_deg = 0.0;  // for markers on a line: how far the line turned
  double uncertainty_mm = 0.0;  // the largest marker uncertainty (along the line for 5-DOF); 0 before a fit
  int dof = 0;                  // 6, or 5 for markers on one line; 0 before a fit
};

struct LearnedTool {
  ToolDefinition tool;
  std::vector<double> marker_uncertainty_mm;       // per marker
  double rms_residual_mm = 0.0;                    // of every view's markers after the joint fit
  std::vector<Eigen::Isometry3d> tracker_from_tool;  // per view used, in the learned frame
  ToolLearningProgress progress;
};

// Why no tool can be learned from what was shown (fewer than 3 markers, not rigid, too little
// rotation, too few views).
class ToolLearningError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ToolLearner {
 public:
  explicit ToolLearner(ToolLearningOptions options = {});
  // One frame: its unexplained markers (tracker frame, mm) and the cameras' centres (for the facing
  // side). Non-finite points are ignored.
  void Add(const std::vector<Eigen::Vector3d>& markers, const std::vector<Eigen::Vector3d>& camera_centres);
  // Refits (cheap for hundreds of views) and reports.
  ToolLearningProgress Progress() const;
  // The target uncertainty is reached with enough views and rotation.
  bool Done() const;
  // The tool named `name` (min_visible_markers: min(4, markers); facing when every view saw it from
  // within 75 deg of the mean side). Throws ToolLearningError with the reason.
  LearnedTool Finish(const std::string& name) const;

 private:
  struct Frame {
    std::vector<Eigen::Vector3d> markers;
    Eigen::Vector3d cameras = Eigen::Vector3d::Zero();  // their mean centre
  };
  ToolLearningOptions options_;
  std::vector<Frame> frames_;
};

// The tip of a (learned) tool from its poses while it pivoted about the tip in a divot: the one-step
// pivot (Calibration/pivot_calibration.h), or for a 5-DOF tool the tip on its axis
// (Calibration/axis_pivot_calibration.h); the tip is set in *tool. Throws PivotCalibrationError as
// those do (too few poses, too little rotation, an error above options.max_error_mm).
PivotResult PivotTip(ToolDefinition* tool, const std::vector<Eigen::Isometry3d>& tracker_from_tool,
                     const PivotOptions& options = {});

// The best correspondence of `points` to `reference` (same size, at most 9): perm[i] is the point that
// plays reference marker i, chosen to minimise the largest inter-marker distance change, which is
// returned in *misfit_mm. Exhaustive with pruning at `tolerance_mm` (misfit above it: empty).
std::vector<int> MatchByDistances(const std::vector<Eigen::Vector3d>& reference,
                                  const std::vector<Eigen::Vector3d>& points, double tolerance_mm,
                                  double* misfit_mm);

}  // namespace nir
