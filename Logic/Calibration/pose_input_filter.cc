// IGSIO's calibration input filter: vtkIGSIOAbstractStylusCalibrationAlgo::InsertNextCalibrationPoint
// with igsioMath::GetPositionDifference and GetOrientationDifference (IGSIOCommon/igsioMath.cxx).
#include "Calibration/pose_input_filter.h"

#include <algorithm>
#include <cmath>

namespace nir {

double PositionDifferenceMm(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}

double OrientationDifferenceDeg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const Eigen::Matrix3d difference = a.linear() * b.linear().transpose();
  // The angle from the trace is exact to ~1e-8 rad near 0; the quaternion form is exact everywhere.
  const Eigen::Quaterniond q(difference);
  const double angle = 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
  return angle * 180.0 / M_PI;
}

bool PoseInputFilter::Offer(const Eigen::Isometry3d& tracker_from_tool) {
  if (last_kept_) {
    // IGSIO skips when either difference is under its threshold.
    if (PositionDifferenceMm(tracker_from_tool, *last_kept_) < options_.min_position_mm ||
        OrientationDifferenceDeg(tracker_from_tool, *last_kept_) < options_.min_orientation_deg) {
      return false;
    }
  }
  last_kept_ = tracker_from_tool;
  return true;
}

std::vector<bool> FilterPoses(const std::vector<Eigen::Isometry3d>& tracker_from_tool,
                              const PoseInputFilterOptions& options) {
  PoseInputFilter filter(options);
  std::vector<bool> kept;
  kept.reserve(tracker_from_tool.size());
  for (const auto& pose : tracker_from_tool) kept.push_back(filter.Offer(pose));
  return kept;
}

}  // namespace nir
