// The input filter of IGSIO's stylus calibration (IGSIOCalibration/
// vtkIGSIOAbstractStylusCalibrationAlgo.cxx, InsertNextCalibrationPoint): a pose is skipped when it
// moved less than min_position_mm OR turned less than min_orientation_deg from the last pose kept,
// so a tool held still does not pile up copies of one pose. SlicerIGT's defaults
// (PivotCalibration/Logic/vtkSlicerPivotCalibrationLogic.cxx): 3 mm and 5 deg for pivot, 0 mm and
// 5 deg for spin (the tool origin may sit on the shaft and not move while spinning).
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <vector>

namespace nir {

struct PoseInputFilterOptions {
  double min_position_mm = 3.0;
  double min_orientation_deg = 5.0;
};

inline PoseInputFilterOptions PivotInputFilter() { return {3.0, 5.0}; }
inline PoseInputFilterOptions SpinInputFilter() { return {0.0, 5.0}; }

// Distance between the tool origins, mm, and the angle of a * b^-1, degrees in [0, 180]
// (igsioMath::GetPositionDifference, GetOrientationDifference).
double PositionDifferenceMm(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);
double OrientationDifferenceDeg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);

// The live filter: Offer() says whether a pose is kept; the first pose always is.
class PoseInputFilter {
 public:
  explicit PoseInputFilter(const PoseInputFilterOptions& options = {}) : options_(options) {}
  bool Offer(const Eigen::Isometry3d& tracker_from_tool);
  void Reset() { last_kept_.reset(); }
  const PoseInputFilterOptions& options() const { return options_; }

 private:
  PoseInputFilterOptions options_;
  std::optional<Eigen::Isometry3d> last_kept_;
};

// The same over a recorded sequence: true for each pose kept.
std::vector<bool> FilterPoses(const std::vector<Eigen::Isometry3d>& tracker_from_tool,
                              const PoseInputFilterOptions& options);

}  // namespace nir
