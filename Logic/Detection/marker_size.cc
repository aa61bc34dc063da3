// Pinhole magnification of a sphere (see marker_size.h). A sphere of radius R at distance Z subtends
// a cone of half-angle asin(R/Z); for R << Z its image diameter is f * 2R / Z.
#include "Detection/marker_size.h"

#include <stdexcept>

namespace nir {

MarkerSizeRange ExpectedMarkerDiameterPx(const CameraModel& camera, double sphere_diameter_mm,
                                         double near_mm, double far_mm, double tolerance) {
  if (!(near_mm > 0.0) || !(far_mm >= near_mm) || !(sphere_diameter_mm > 0.0)) {
    throw std::invalid_argument("marker size: need 0 < near <= far and a positive sphere diameter");
  }
  MarkerSizeRange range;
  range.min_diameter_px = camera.focal_px() * sphere_diameter_mm / far_mm * (1.0 - tolerance);
  range.max_diameter_px = camera.focal_px() * sphere_diameter_mm / near_mm * (1.0 + tolerance);
  return range;
}

}  // namespace nir
