// Rays through the lens for ray casting: the undistorted normalized coordinates of every pixel corner,
// computed on demand in tiles (Newton undistortion of CameraModel) and cached. Sub-pixel samples are
// interpolated bilinearly between a pixel's four corners; the lens map is smooth at the pixel scale, so
// the interpolation error is below 1e-3 px even with the paper's right lens (k3 = -10.3).
// Pixel (u, v) covers [u - 0.5, u + 0.5] x [v - 0.5, v + 0.5] (OpenCV convention, centres at integers).
// Corners beyond the lens's one-to-one region have no ray: nothing there is drawn, so a point that the
// distortion polynomial would fold into the image never appears.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "Geometry/camera_model.h"

namespace nir {

class LensRayCache {
 public:
  explicit LensRayCache(const CameraModel& camera);
  const CameraModel& camera() const { return camera_; }

  // Normalized coordinates of corner (i, j), i in [0, width], j in [0, height]: pixel position
  // (i - 0.5, j - 0.5). False where the corner has no preimage in the lens's valid region.
  bool Corner(int i, int j, float* x, float* y);
  // Normalized coordinates of the s x s sample centres of pixel (u, v), row-major, into xs and ys
  // (s*s each). False if a corner of the pixel has no ray (the pixel is then not drawn).
  bool PixelSamples(int u, int v, int s, double* xs, double* ys);

  // Not thread-safe (the cache fills lazily): one cache per rendering thread.
 private:
  static constexpr int kTile = 32;
  struct Tile {
    std::vector<float> xy;  // (kTile x kTile) corners, NaN where no ray
  };
  const Tile& TileAt(int tx, int ty);

  CameraModel camera_;
  int tiles_x_, tiles_y_;
  std::vector<std::unique_ptr<Tile>> tiles_;
};

}  // namespace nir
