// Spin calibration: the direction of a tool's shaft in the tool frame, from poses of the tool spun
// about its shaft, and the tip frame oriented along it. Follows IGSIO
// IGSIOCalibration/vtkIGSIOSpinCalibrationAlgo.cxx (DoSpinCalibrationInternal) and the shaft
// conventions of vtkIGSIOAbstractStylusCalibrationAlgo.cxx (UpdateShaftDirection,
// FlipShaftDirection), as SlicerIGT's Pivot Calibration module uses them:
//  - each consecutive pair gives the relative rotation Q_i = R_i^T R_{i-1} (tool frame), whose axis
//    is the shaft; the shaft is the eigenvector of the smallest eigenvalue of
//    A = sum_i (Q_i - I)^T (Q_i - I), and the error sqrt(lambda_min / N) (IGSIO's
//    SpinCalibrationErrorMm: an RMS distance between unit vectors, angle = acos(1 - e^2 / 2));
//  - the tip frame ("needle orientation protocol"): its -Z runs along the shaft, its X is the tool's
//    X made perpendicular to the shaft, or the tool's Y when the shaft lies within 20 deg of the
//    tool's X; Y = Z x X;
//  - auto-orient: the shaft's sign is chosen so that the tip offset, seen in the tip frame, points
//    along +Z, i.e. -Z runs from the tip back toward the tool's markers;
//  - flip: a 180 deg turn of the tip frame about its secondary axis (X, or Y as above).
// Refusals (calibration_outcome.h): fewer than 10 poses (kNotEnoughPoints, IGSIO's fixed minimum);
// a largest rotation from the first pose under 15 deg (kNotEnoughVariation); non-finite or
// non-rotation poses (kInvalidInput); an error above max_error when set (kHighError).
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "Calibration/calibration_outcome.h"

namespace nir {

struct SpinOptions {
  int min_poses = 10;
  double min_orientation_difference_deg = 15.0;
  // Snap the shaft to the nearest tool axis (IGSIO snapRotation: the shaft is known to lie along
  // one, not which).
  bool snap_rotation = false;
  // Choose the shaft's sign from the tip offset (needs the tip; IGSIO autoOrient).
  bool auto_orient = true;
  // When >= 0, an error above this is refused with kHighError (SlicerIGT's target 0.01).
  double max_error = -1.0;
};

struct SpinResult {
  // The tip frame: rotation from the spin, translation the tip offset given (zero without one).
  // p_tool = tool_from_tip * p_tip.
  Eigen::Isometry3d tool_from_tip = Eigen::Isometry3d::Identity();
  Eigen::Vector3d shaft_in_tool = Eigen::Vector3d::UnitZ();  // unit; the tip frame's -Z
  double error = 0.0;      // IGSIO's sqrt(lambda_min / N)
  double error_deg = 0.0;  // the same as an angle, acos(1 - error^2 / 2)
  int poses_used = 0;
  double orientation_difference_deg = 0.0;  // largest rotation from the first pose
  bool flipped_by_auto_orient = false;
};

// tracker_from_tool: consecutive poses of the spinning tool. tip_in_tool: the pivot result, for the
// tip frame's translation and auto-orient; without it the shaft's sign is arbitrary.
SpinResult CalibrateSpin(const std::vector<Eigen::Isometry3d>& tracker_from_tool,
                         const SpinOptions& options = {},
                         const std::optional<Eigen::Vector3d>& tip_in_tool = std::nullopt);

// The tip frame of a shaft direction (unit or not, tool frame) with the secondary axis as above.
Eigen::Matrix3d TipRotationFromShaft(const Eigen::Vector3d& shaft_in_tool);
// IGSIO UpdateShaftDirection: flips when the tip offset, in the tip frame, has a negative Z.
Eigen::Isometry3d AutoOrientShaft(const Eigen::Isometry3d& tool_from_tip, bool* flipped = nullptr);
// IGSIO FlipShaftDirection: 180 deg about the tip frame's secondary axis; the origin stays.
Eigen::Isometry3d FlipShaftDirection(const Eigen::Isometry3d& tool_from_tip);

}  // namespace nir
