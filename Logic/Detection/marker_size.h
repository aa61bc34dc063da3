// Expected image size of a marker sphere over the working range: pinhole magnification f * D / Z,
// widened by a tolerance for lens distortion (local magnification), blur and calibration error.
#pragma once

#include "Geometry/camera_model.h"

namespace nir {

struct MarkerSizeRange {
  double min_diameter_px = 0.0;
  double max_diameter_px = 0.0;
};

// Sphere of diameter sphere_diameter_mm seen between near_mm and far_mm; the range is
// [f D / far * (1 - tolerance), f D / near * (1 + tolerance)].
MarkerSizeRange ExpectedMarkerDiameterPx(const CameraModel& camera, double sphere_diameter_mm,
                                         double near_mm, double far_mm, double tolerance);

}  // namespace nir
