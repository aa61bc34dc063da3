// 5-DOF pivot: Yaniv 2015's algebraic one-step pivot calibration with the tip on the tool's axis.
#include "Calibration/axis_pivot_calibration.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>

namespace nir {

double AxisSpreadDeg(const std::vector<Eigen::Isometry3d>& tracker_from_tool) {
  double widest = 0.0;
  for (const auto& pose : tracker_from_tool) {
    const double c = std::clamp(pose.linear().col(2).dot(tracker_from_tool.front().linear().col(2)), -1.0, 1.0);
    widest = std::max(widest, std::acos(c) * 180.0 / M_PI);
  }
  return widest;
}

PivotResult CalibrateAxisPivot(const std::vector<Eigen::Isometry3d>& tracker_from_tool, const PivotOptions& options) {
  const int n = static_cast<int>(tracker_from_tool.size());
  if (n < std::max(2, options.min_poses))
    throw PivotCalibrationError(CalibrationOutcome::kNotEnoughPoints,
                                std::to_string(n) + " poses, at least " + std::to_string(std::max(2, options.min_poses)) +
                                    " needed");
  for (int i = 0; i < n; ++i)
    if (!tracker_from_tool[i].matrix().allFinite())
      throw PivotCalibrationError(CalibrationOutcome::kInvalidInput, "pose " + std::to_string(i) + " is not finite");
  const double spread = AxisSpreadDeg(tracker_from_tool);
  if (spread < options.min_orientation_difference_deg)
    throw PivotCalibrationError(CalibrationOutcome::kNotEnoughVariation,
                                "the tool's axis turned by at most " + std::to_string(spread) + " deg, at least " +
                                    std::to_string(options.min_orientation_difference_deg) + " needed");
  Eigen::MatrixXd a(3 * n, 4);
  Eigen::VectorXd b(3 * n);
  for (int i = 0; i < n; ++i) {
    a.block<3, 1>(3 * i, 0) = tracker_from_tool[i].linear().col(2);
    a.block<3, 3>(3 * i, 1) = -Eigen::Matrix3d::Identity();
    b.segment<3>(3 * i) = -tracker_from_tool[i].translation();
  }
  const Eigen::Vector4d x = a.colPivHouseholderQr().solve(b);
  if (!x.allFinite()) throw PivotCalibrationError(CalibrationOutcome::kFailed, "the least-squares system has no solution");
  PivotResult result;
  result.tip_in_tool = Eigen::Vector3d(0.0, 0.0, x(0));
  result.pivot_in_tracker = x.tail<3>();
  result.poses_given = result.poses_used = n;
  result.used.assign(n, true);
  double sum_sq = 0.0, sum = 0.0;
  for (const auto& pose : tracker_from_tool) {
    const double r = (pose * result.tip_in_tool - result.pivot_in_tracker).norm();
    result.residuals_mm.push_back(r);
    sum_sq += r * r;
    sum += r;
    result.max_mm = std::max(result.max_mm, r);
  }
  result.rms_distance_mm = result.rms_mm = std::sqrt(sum_sq / n);
  result.rms_coordinate_mm = std::sqrt(sum_sq / (3.0 * n));
  result.mean_distance_mm = sum / n;
  result.orientation_difference_deg = result.rotation_range_deg = spread;
  if (options.max_error_mm >= 0.0 && result.mean_distance_mm > options.max_error_mm)
    throw PivotCalibrationError(CalibrationOutcome::kHighError,
                                "mean tip-to-pivot distance " + std::to_string(result.mean_distance_mm) +
                                    " mm, above the maximum " + std::to_string(options.max_error_mm) + " mm");
  return result;
}

}  // namespace nir
