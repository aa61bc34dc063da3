// Spin calibration after IGSIO IGSIOCalibration/vtkIGSIOSpinCalibrationAlgo.cxx and
// vtkIGSIOAbstractStylusCalibrationAlgo.cxx (secondary axis: IGSIOCommon/igsioMath.cxx
// ComputeSecondaryAxis). See spin_calibration.h.
#include "Calibration/spin_calibration.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "Calibration/pivot_calibration.h"

namespace nir {
namespace {

constexpr double kParallelAngleThresholdDeg = 20.0;
const Eigen::Vector3d kShaftAxisInTip(0.0, 0.0, -1.0);
const Eigen::Vector3d kOrthogonalAxis = Eigen::Vector3d::UnitX();
const Eigen::Vector3d kBackupAxis = Eigen::Vector3d::UnitY();

// igsioMath::ComputeSecondaryAxis: the tool's X, unless the shaft is within 20 deg of (anti)parallel
// to it; then the tool's Y.
Eigen::Vector3d SecondaryAxis(const Eigen::Vector3d& shaft) {
  const double cosine = std::clamp(shaft.normalized().dot(kOrthogonalAxis), -1.0, 1.0);
  const double angle = std::acos(std::abs(cosine));  // folded into [0, pi/2], as IGSIO does
  return angle < kParallelAngleThresholdDeg * M_PI / 180.0 ? kBackupAxis : kOrthogonalAxis;
}

void CheckSpinPoses(const std::vector<Eigen::Isometry3d>& poses) {
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Matrix3d r = poses[i].linear();
    if (!poses[i].matrix().allFinite() ||
        (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 ||
        r.determinant() < 0.0) {
      throw PivotCalibrationError(CalibrationOutcome::kInvalidInput,
                                  "spin pose " + std::to_string(i) +
                                      " is not a finite rigid transform");
    }
  }
}

}  // namespace

Eigen::Matrix3d TipRotationFromShaft(const Eigen::Vector3d& shaft_in_tool) {
  const Eigen::Vector3d shaft = shaft_in_tool.normalized();
  Eigen::Vector3d x = SecondaryAxis(shaft);
  x = (x - x.dot(shaft) * shaft).normalized();
  // IGSIO registers (shaft axis, secondary axis) of the tip frame onto the tool's with an SVD; for
  // two orthonormal pairs that rotation is this one in closed form: X = x, Z = -shaft, Y = Z x X.
  const Eigen::Vector3d z = -shaft;
  Eigen::Matrix3d rotation;
  rotation.col(0) = x;
  rotation.col(1) = z.cross(x);
  rotation.col(2) = z;
  return rotation;
}

Eigen::Isometry3d FlipShaftDirection(const Eigen::Isometry3d& tool_from_tip) {
  const Eigen::Vector3d shaft = tool_from_tip.linear() * kShaftAxisInTip;
  // IGSIO takes the secondary axis of the shaft as a tip-frame axis and turns about it.
  const Eigen::Vector3d axis = SecondaryAxis(shaft);
  Eigen::Isometry3d flipped = tool_from_tip;
  flipped.linear() = tool_from_tip.linear() * Eigen::AngleAxisd(M_PI, axis).toRotationMatrix();
  return flipped;
}

Eigen::Isometry3d AutoOrientShaft(const Eigen::Isometry3d& tool_from_tip, bool* flipped) {
  const Eigen::Vector3d tip_in_tip_frame =
      tool_from_tip.linear().transpose() * tool_from_tip.translation();
  const bool flip = kShaftAxisInTip.dot(tip_in_tip_frame) > 0.0;
  if (flipped) *flipped = flip;
  return flip ? FlipShaftDirection(tool_from_tip) : tool_from_tip;
}

SpinResult CalibrateSpin(const std::vector<Eigen::Isometry3d>& tracker_from_tool,
                         const SpinOptions& options,
                         const std::optional<Eigen::Vector3d>& tip_in_tool) {
  CheckSpinPoses(tracker_from_tool);
  const int n = static_cast<int>(tracker_from_tool.size());
  if (n < options.min_poses) {
    throw PivotCalibrationError(CalibrationOutcome::kNotEnoughPoints,
                                "spin: " + std::to_string(n) + " poses, at least " +
                                    std::to_string(options.min_poses) + " needed");
  }
  SpinResult result;
  result.poses_used = n;
  result.orientation_difference_deg = MaxOrientationDifferenceFromFirstDeg(tracker_from_tool);
  if (result.orientation_difference_deg < options.min_orientation_difference_deg) {
    std::ostringstream message;
    message.precision(3);
    message << "spin: not enough variation: the largest rotation from the first pose is "
            << result.orientation_difference_deg << " deg, at least "
            << options.min_orientation_difference_deg << " deg needed: spin the tool further";
    throw PivotCalibrationError(CalibrationOutcome::kNotEnoughVariation, message.str());
  }
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  for (int i = 1; i < n; ++i) {
    const Eigen::Matrix3d q =
        tracker_from_tool[i].linear().transpose() * tracker_from_tool[i - 1].linear() -
        Eigen::Matrix3d::Identity();
    a += q.transpose() * q;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(a);
  Eigen::Vector3d shaft = eigen.eigenvectors().col(0).normalized();
  if (options.snap_rotation) {
    int axis = 0;
    shaft.cwiseAbs().maxCoeff(&axis);
    shaft = Eigen::Vector3d::Unit(axis);  // the sign is settled by auto-orient
  }
  // IGSIO divides by the number of poses, not of pairs.
  result.error = std::sqrt(std::max(eigen.eigenvalues()(0), 0.0) / n);
  result.error_deg =
      std::acos(std::clamp(1.0 - result.error * result.error / 2.0, -1.0, 1.0)) * 180.0 / M_PI;
  result.tool_from_tip.linear() = TipRotationFromShaft(shaft);
  if (tip_in_tool) {
    result.tool_from_tip.translation() = *tip_in_tool;
    if (options.auto_orient) {
      result.tool_from_tip = AutoOrientShaft(result.tool_from_tip, &result.flipped_by_auto_orient);
    }
  }
  result.shaft_in_tool = result.tool_from_tip.linear() * kShaftAxisInTip;
  if (options.max_error >= 0.0 && result.error > options.max_error) {
    std::ostringstream message;
    message.precision(3);
    message << "spin: error too high: " << result.error << " (" << result.error_deg
            << " deg), at most " << options.max_error << " accepted";
    throw PivotCalibrationError(CalibrationOutcome::kHighError, message.str());
  }
  return result;
}

}  // namespace nir
