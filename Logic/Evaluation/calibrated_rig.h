// The "calibrated rig" arm of the evaluation: the rig the user would have after `nirtrack calibrate`,
// obtained the same way: board views (checkerboard or ChArUco) rendered by the simulator through the true rig
// (Simulation/checkerboard_sequence.h), corners found and Zhang's stereo calibration run by the
// calibration library (Calibration/stereo_calibration.h). Done once per evaluation run.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "Calibration/stereo_calibration.h"
#include "Geometry/stereo_rig.h"
#include "Simulation/sensor_model.h"

namespace nir {

struct RigCalibrationOptions {
  int views = 20;
  std::uint64_t seed = 1;
  std::string board = "checkerboard:9x6:50";  // a --board spec, as for nirtrack calibrate
  SensorParameters sensor;                     // same sensor as the tracking scenes
};

struct CalibratedRig {
  StereoCalibrationResult calibration;   // calibration.rig is the rig to track with
  double seconds = 0.0;                  // rendering + corner detection + calibration
  // How far the calibration is from the truth (for the report).
  double focal_error_left_px = 0.0;      // fx, fy errors, largest of the two
  double focal_error_right_px = 0.0;
  double baseline_error_mm = 0.0;        // |T| estimated - true
  double rotation_error_deg = 0.0;       // angle of R_est R_true^T
};

// Throws CalibrationError (from the library) if the rendered views cannot calibrate.
CalibratedRig CalibrateRenderedRig(const StereoRig& truth, const RigCalibrationOptions& options,
                                   const std::function<void(const std::string&)>& progress = {});

}  // namespace nir
