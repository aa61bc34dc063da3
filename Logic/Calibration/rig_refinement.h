// Refinement of the right camera's pose against the left (right_from_left) from tools of known
// geometry seen by both cameras over a window of frames (docs/calibration.md, "Refinement"): a bundle
// adjustment (Triggs, McLauchlan, Hartley & Fitzgibbon, "Bundle Adjustment -- A Modern Synthesis",
// Vision Algorithms 1999; solved with Ceres Solver, as COLMAP's src/colmap/estimators/bundle_adjustment
// does). Unknowns: the update of right_from_left (6) and every observed tool's tracker_from_tool in every
// frame (6 each); residuals: the tool model's markers projected into both cameras against the detected
// centres (undistorted, normalized coordinates scaled by the focal length: pixels), each divided by the
// centre's uncertainty, under a Huber loss. The tools' known marker distances give the metric scale.
// By default the intrinsics stay fixed. With `refine_focal`, the right camera's focal length (a
// relative change of fx, fy and skew together) is an unknown too, refined only where the window
// determines it (Hartley & Zisserman 2004, sec. 18.1: the same bundle with the calibration free). The
// left camera's stays: a change common to both focal lengths moves every tool along its line of
// sight by the same fraction, which tools of known geometry barely see (only through perspective
// across a tool's depth), so that it cannot be told from the tools' own positions.
// The left camera is the tracker frame, so there is no gauge freedom.
//
// Acceptance (like OptiTrack Motive's continuous calibration, never from too little or from spurious
// data): enough frames and markers, tool positions spread over an area of the working volume, a
// well-determined update (its 6x6 covariance, ceres::Covariance, propagated to the triangulated points
// of the window: their predicted extra error), and held-out frames (every k-th frame, not used in the
// fit) whose reprojection residuals fall with the new rig.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "Detection/marker_observation.h"
#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Recognition/tool_match.h"

namespace nir {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// One tool in one frame: its markers seen in both views, and a first pose.
struct ToolSighting {
  int tool = -1;                              // index into the tools
  std::vector<int> markers;                   // the tool's marker indices
  std::vector<Eigen::Vector2d> left, right;   // undistorted normalized centres, one per marker
  std::vector<double> left_sigma_px, right_sigma_px;
  Eigen::Isometry3d tracker_from_tool = Eigen::Isometry3d::Identity();  // initial estimate
};

struct RefinementFrame {
  std::string name;
  std::vector<ToolSighting> sightings;
};

// The sightings of one frame from the recognizer's matches: every matched tool with at least
// `min_markers` markers seen in both views; its first pose fitted rigidly to the triangulated markers.
RefinementFrame CollectSightings(const std::vector<ToolDefinition>& tools, const FrameMatches& matches,
                                 const ViewDetections& left, const ViewDetections& right,
                                 double default_sigma_px = 0.1, int min_markers = 4);

struct RigRefinementOptions {
  int min_frames = 20;              // frames with sightings in the window
  int min_markers = 160;            // markers seen in both views, summed over the window
  // Tool positions must cover an area: the standard deviation along their second principal axis, mm.
  double min_spread_mm = 30.0;
  // The update's uncertainty must add less than this to a triangulated point of the window (1 sigma,
  // RMS over the window's tool positions), mm: a tenth of the 1 mm tip target of docs/calibration.md.
  double max_point_sigma_mm = 0.1;
  int held_out_every = 4;           // every k-th frame is held out of the fit and evaluates it
  double huber_sigma = 3.0;         // Huber loss knee, in units of a centre's uncertainty
  double default_sigma_px = 0.1;    // a centre that reports no uncertainty
  int max_iterations = 100;
  // Also the right camera's focal length. Refined only when the tools' depths spread by min_spread_mm
  // (standard deviation) and it leaves less than max_point_sigma_mm on a triangulated point together
  // with the pose update; otherwise the pose alone is refined and RigRefinementResult::focal.note
  // says why.
  bool refine_focal = false;
};

struct RigRefinementResult {
  bool accepted = false;
  std::string reason;               // why it was refused; on acceptance a one-line summary
  StereoRig rig;                    // the refined rig when accepted, the input rig otherwise
  bool solved = false;              // a fit was made (proposed, update and covariance are meaningful)
  Eigen::Isometry3d proposed_right_from_left = Eigen::Isometry3d::Identity();
  // new_right_from_old = [exp(rotation) | translation]: rotation vector (rad) then translation (mm),
  // in the right camera's frame (x across the image, y down, z along the optical axis).
  Vector6d update = Vector6d::Zero();
  Matrix6d covariance = Matrix6d::Zero();  // of `update`, scaled by the fit's variance factor (>= 1)
  double variance_factor = 1.0;     // the fit's chi-square per degree of freedom
  int frames = 0, fit_frames = 0, held_out_frames = 0;
  int markers = 0;                  // markers seen in both views, whole window
  double spread_mm = 0.0;
  double depth_spread_mm = 0.0;     // standard deviation of the tool positions' depths; the focal length needs min_spread_mm
  double point_sigma_mm = 0.0;      // predicted extra error of a triangulated point (see options)
  double fit_rms_before_px = 0.0, fit_rms_after_px = 0.0;          // fit frames, old and new rig
  double held_out_rms_before_px = 0.0, held_out_rms_after_px = 0.0;
  // With refine_focal: the fit with the right camera's focal length free.
  struct RightFocalFit {
    bool solved = false;   // the fit was made and determined (change, sigma, variance_inflation meaningful)
    bool refined = false;  // its change is in `rig`
    double change = 0.0;   // relative: new f = (1 + change) old f
    double sigma = 0.0;    // 1 sigma of `change`
    // Its variance with the pose free over its variance with the pose known: 1 when the window tells
    // them apart, large when they trade for each other (tools at one place: thousands).
    double variance_inflation = 0.0;
    double point_sigma_mm = 0.0;  // point_sigma_mm of that fit
    std::string note;             // why the focal length was kept, when it was
  } focal;
  int iterations = 0;
  double seconds = 0.0;
  // "accepted: 0.048 deg, 0.21 mm (rotation sigma 0.002 deg, ...)" or "refused: ...".
  std::string Summary() const;
};

// Refines rig.right_from_left from the window. Never throws on weak data: refuses with the reason.
// Throws std::invalid_argument when a sighting names a tool or marker that does not exist.
RigRefinementResult RefineRig(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                              const std::vector<RefinementFrame>& window, const RigRefinementOptions& options = {});

// The rig with its right camera's focal length changed by (1 + change): fx, fy and skew scaled, the
// principal point and lens kept.
StereoRig WithRightFocalChange(const StereoRig& rig, double change);

// new_right_from_old of a rig change, as RigRefinementResult::update (rotation vector, translation).
Vector6d RightCameraUpdate(const Eigen::Isometry3d& old_right_from_left, const Eigen::Isometry3d& new_right_from_left);

}  // namespace nir
