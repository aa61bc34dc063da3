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
// Every method refuses input it cannot calibrate from: too few poses, too small a rotation range, or
// rotations all about one axis (the tip is then undetermined along it).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace nir {

enum class PivotMethod { kAlgebraicOneStep, kAlgebraicTwoStep, kSphereFit, kRansac };

// "aos", "two-step", "sphere", "ransac".
const char* ToString(PivotMethod method);
// Throws std::invalid_argument naming the accepted values.
PivotMethod PivotMethodFromString(const std::string& name);

struct PivotOptions {
  PivotMethod method = PivotMethod::kAlgebraicOneStep;
  int min_poses = 10;
  // Largest rotation between any two poses must reach this.
  double min_rotation_range_deg = 15.0;
  // The rotation spread in the worst-determined direction (see PivotResult::weakest_spread_deg)
  // must reach this, or the tip is undetermined along that direction.
  double min_weakest_spread_deg = 3.0;
  // RANSAC: a pose is an inlier if |R_i p_tool + t_i - p_pivot| is below this (mm).
  double ransac_inlier_threshold_mm = 1.0;
  int ransac_iterations = 500;
  std::uint32_t ransac_seed = 1;
};

struct PivotResult {
  PivotMethod method = PivotMethod::kAlgebraicOneStep;
  Eigen::Vector3d tip_in_tool = Eigen::Vector3d::Zero();       // p_tool, mm, tool frame
  Eigen::Vector3d pivot_in_tracker = Eigen::Vector3d::Zero();  // p_pivot, mm, tracker frame
  // Per pose i (all input poses): |R_i p_tool + t_i - p_pivot|, mm.
  std::vector<double> residuals_mm;
  double rms_mm = 0.0;       // over the poses used
  double max_mm = 0.0;       // over the poses used
  int poses_given = 0;
  int poses_used = 0;        // inliers for RANSAC, all poses otherwise
  std::vector<bool> used;    // per pose
  double rotation_range_deg = 0.0;   // largest rotation between two used poses
  // sqrt of the smallest eigenvalue of mean_i (R_i - R_mean)^T (R_i - R_mean), as an angle
  // (2 asin(s/2)): how far the poses rotate the worst-determined tool direction.
  double weakest_spread_deg = 0.0;
};

// Input the calibration cannot use; the message says why (counts, degrees).
class PivotCalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// tracker_from_tool: one pose per recorded frame (p_tracker = pose * p_tool). Throws
// PivotCalibrationError on too few poses, too little rotation, single-axis rotation, non-finite
// poses, or (RANSAC) too few inliers.
PivotResult CalibratePivot(const std::vector<Eigen::Isometry3d>& tracker_from_tool,
                           const PivotOptions& options = {});

// The rotation measures of PivotResult for a pose set, without calibrating.
double RotationRangeDeg(const std::vector<Eigen::Isometry3d>& tracker_from_tool);
double WeakestRotationSpreadDeg(const std::vector<Eigen::Isometry3d>& tracker_from_tool);

}  // namespace nir
