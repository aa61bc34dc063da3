// Pivot calibration of a tracked tool: the tool is rotated about its tip held in a fixed divot, and
// the tip offset (tool frame) and the pivot point (tracker frame) are estimated from the recorded
// tracker_from_tool poses. Methods follow Z. Yaniv, "Which pivot calibration?", SPIE Medical Imaging
// 2015 (doi 10.1117/12.2081348):
//  - kAlgebraicOneStep ("aos"): linear least squares of [R_i | -I] [p_tool; p_pivot] = -t_i.
//  - kAlgebraicTwoStep ("two-step"): the tool origins t_i lie on a sphere about the pivot: a linear
//    (Kasa) sphere fit gives the pivot, then p_tool = mean_i R_i^T (p_pivot - t_i).
//  - kSphereFit ("sphere"): geometric sphere fit (Gauss-Newton on |t_i - c| - r, seeded by the
//    algebraic fit) of the tool origins, then the tool offset as in the two-step method.
//  - kRansac ("ransac"): RANSAC (Fischler & Bolles 1981) over minimal 3-pose aos systems, then aos on
//    the inliers.
//  - kIterativeThreeSigma ("3sigma"): aos with IGSIO's iterative outlier removal
//    (IGSIOCalibration/vtkIGSIOPivotCalibrationAlgo.cxx GetPivotPointPosition, IGSIOCommon/
//    igsioMath.cxx LSQRMinimize and RemoveOutliersFromLSQR): solve, drop every equation (one
//    coordinate of one pose) whose residual is 3 standard deviations or more from the mean residual,
//    repeat until none is dropped; a pose with a dropped equation counts as an outlier.
// Every method refuses input it cannot calibrate from, with an outcome code (calibration_outcome.h):
// too few poses (kNotEnoughPoints); an orientation spread under 15 deg, IGSIO's
// NOT_ENOUGH_VARIATION test, or rotations all about one axis, which leave the tip undetermined along
// it (kNotEnoughVariation); a mean error above the maximum when one is set (kHighError); non-finite
// or non-rotation poses (kInvalidInput).
//
// Three error measures are reported, since users compare with tools that define it differently
// (per used pose i, r_i = R_i p_tool + t_i - p_pivot):
//  - rms_coordinate_mm = sqrt(sum |r_i|^2 / 3N): scikit-surgerycalibration's residual_error
//    (sksurgerycalibration/algorithms/pivot.py, _residual_error_direct: RMS over the 3N rows);
//  - rms_distance_mm = sqrt(sum |r_i|^2 / N): the RMS tip distance to the pivot (= sqrt(3) times the
//    former);
//  - mean_distance_mm = sum |r_i| / N: SlicerIGT's "RMSE" (IGSIO ComputePivotCalibrationError, the
//    mean distance of each pose's tip to the pivot).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "Calibration/calibration_outcome.h"

namespace nir {

enum class PivotMethod { kAlgebraicOneStep, kAlgebraicTwoStep, kSphereFit, kRansac, kIterativeThreeSigma };

// "aos", "two-step", "sphere", "ransac", "3sigma".
const char* ToString(PivotMethod method);
// Throws std::invalid_argument naming the accepted values.
PivotMethod PivotMethodFromString(const std::string& name);

struct PivotOptions {
  PivotMethod method = PivotMethod::kAlgebraicOneStep;
  int min_poses = 10;
  // IGSIO's MinimumOrientationDifferenceDegrees: the largest rotation of any pose from the first
  // must reach this (vtkIGSIOAbstractStylusCalibrationAlgo::GetMaximumToolOrientationDifferenceDegrees).
  double min_orientation_difference_deg = 15.0;
  // The rotation spread in the worst-determined direction (see PivotResult::weakest_spread_deg)
  // must reach this, or the tip is undetermined along that direction.
  double min_weakest_spread_deg = 3.0;
  // RANSAC: a pose is an inlier if |R_i p_tool + t_i - p_pivot| is below this (mm).
  double ransac_inlier_threshold_mm = 1.0;
  int ransac_iterations = 500;
  std::uint32_t ransac_seed = 1;
  // 3sigma: an equation is dropped when its residual is this many standard deviations from the mean.
  double outlier_sigma = 3.0;
  // When >= 0, a mean_distance_mm above this is refused with kHighError (SlicerIGT's
  // MaximumCalibrationErrorMm, compared with the same mean distance there).
  double max_error_mm = -1.0;
};

struct PivotResult {
  PivotMethod method = PivotMethod::kAlgebraicOneStep;
  Eigen::Vector3d tip_in_tool = Eigen::Vector3d::Zero();       // p_tool, mm, tool frame
  Eigen::Vector3d pivot_in_tracker = Eigen::Vector3d::Zero();  // p_pivot, mm, tracker frame
  // Per pose i (all input poses): |R_i p_tool + t_i - p_pivot|, mm.
  std::vector<double> residuals_mm;
  double rms_mm = 0.0;       // over the poses used; the same as rms_distance_mm
  double max_mm = 0.0;       // over the poses used
  double rms_coordinate_mm = 0.0;  // scikit-surgerycalibration's RMS over 3N coordinates
  double rms_distance_mm = 0.0;    // RMS of |r_i|
  double mean_distance_mm = 0.0;   // SlicerIGT's (IGSIO's) mean of |r_i|
  int poses_given = 0;
  int poses_used = 0;        // inliers for RANSAC and 3sigma, all poses otherwise
  std::vector<bool> used;    // per pose
  double rotation_range_deg = 0.0;   // largest rotation between two used poses
  double orientation_difference_deg = 0.0;  // largest rotation of a used pose from the first
  // sqrt of the smallest eigenvalue of mean_i (R_i - R_mean)^T (R_i - R_mean), as an angle
  // (2 asin(s/2)): how far the poses rotate the worst-determined tool direction.
  double weakest_spread_deg = 0.0;
};

// tracker_from_tool: one pose per recorded frame (p_tracker = pose * p_tool). Throws
// PivotCalibrationError, whose outcome() says why: too few poses or (RANSAC, 3sigma) inliers, too
// little rotation, single-axis rotation, non-finite poses, an error above max_error_mm.
PivotResult CalibratePivot(const std::vector<Eigen::Isometry3d>& tracker_from_tool,
                           const PivotOptions& options = {});

// The rotation measures of PivotResult for a pose set, without calibrating.
double RotationRangeDeg(const std::vector<Eigen::Isometry3d>& tracker_from_tool);
// IGSIO's orientation spread: the largest rotation of any pose from the first, degrees.
double MaxOrientationDifferenceFromFirstDeg(const std::vector<Eigen::Isometry3d>& tracker_from_tool);
double WeakestRotationSpreadDeg(const std::vector<Eigen::Isometry3d>& tracker_from_tool);

}  // namespace nir
