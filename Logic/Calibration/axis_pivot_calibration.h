// Pivot calibration of a 5-DOF tool (markers on one axis, Geometry/axis_pose.h): its poses fix the
// axis but not the roll, so the tip is sought on the axis only. With d_i the axis (Z column of
// tracker_from_tool_i) and t_i the origin, the tip at p_tool = (0, 0, s) satisfies
// s d_i + t_i = p_pivot: the algebraic one-step method of Z. Yaniv, "Which pivot calibration?", SPIE
// Medical Imaging 2015, restricted to that line (linear least squares of [d_i | -I] [s; p] = -t_i,
// 3N equations in 4 unknowns). The axis directions must spread, or s and p are not determined.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "Calibration/pivot_calibration.h"

namespace nir {

// Largest angle between the first pose's axis (Z column) and any other's, degrees.
double AxisSpreadDeg(const std::vector<Eigen::Isometry3d>& tracker_from_tool);

// options: min_poses, min_orientation_difference_deg (compared with AxisSpreadDeg), max_error_mm;
// the method is always the one-step fit (result.method kAlgebraicOneStep). tip_in_tool = (0, 0, s).
// Throws PivotCalibrationError as CalibratePivot does (too few poses, too little axis spread,
// non-finite poses, error above the maximum).
PivotResult CalibrateAxisPivot(const std::vector<Eigen::Isometry3d>& tracker_from_tool,
                               const PivotOptions& options = {});

}  // namespace nir
