// A calibrated stereo pair: two cameras and the pose of the right camera in the left camera's frame,
// with X_right = R * X_left + T (mm), exactly as cv::stereoCalibrate returns them. The tracker frame
// is the left camera frame.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "Geometry/camera_model.h"

namespace nir {

struct StereoRig {
  CameraModel left;
  CameraModel right;
  Eigen::Isometry3d right_from_left = Eigen::Isometry3d::Identity();
  std::optional<double> rms_reprojection_px;
  std::string calibrated_at;                // ISO date, may be empty
  std::vector<std::string> camera_serials;  // left, right; may be empty

  Eigen::Isometry3d left_from_right() const { return right_from_left.inverse(); }
  // Baseline length in mm.
  double baseline_mm() const { return right_from_left.translation().norm(); }
  // Essential matrix E with x_r^T E x_l = 0 for normalized coordinates (Hartley & Zisserman 9.6).
  Eigen::Matrix3d essential() const;
  // Epipolar tolerance in pixels implied by the calibration quality: a few times the reprojection RMS,
  // never below `floor_px`.
  double epipolar_tolerance_px(double floor_px = 1.0) const;
};

// Error in a rig file: names the file and the key.
class RigFileError : public std::runtime_error {
 public:
  RigFileError(const std::string& file, const std::string& key, const std::string& what);
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_, key_;
};

struct RigLoadReport {
  std::vector<std::string> warnings;  // e.g. "R re-orthonormalised (off by 3.1e-3)"
};

// Loads rig.yml (OpenCV FileStorage YAML) or rig.json (same keys; matrices as nested arrays, flat
// arrays, or OpenCV's {"rows","cols","data"} objects). Validates: sizes, positive finite focal lengths,
// finite numbers, R orthonormal (re-orthonormalised with a warning when off by less than 1e-2 in
// max |R^T R - I|, rejected beyond). Throws RigFileError.
StereoRig LoadRig(const std::string& path, RigLoadReport* report = nullptr);
// Writes YAML unless the path ends with .json. Throws RigFileError on I/O failure.
void SaveRig(const StereoRig& rig, const std::string& path);

// Nearest rotation to M (SVD projection, det +1): Higham 1989 / Horn 1988.
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m);

// The rig of the paper (eq. 24-28), made physically consistent; same as Resources/Rigs/paper_rig.yml.
StereoRig PaperRig();

}  // namespace nir
