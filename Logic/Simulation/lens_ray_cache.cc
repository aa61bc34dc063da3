// Lens ray cache: see lens_ray_cache.h. Undistortion is CameraModel::Undistort (Newton's method inside the
// fold radius); bilinear interpolation of the corner lattice for sub-samples.
#include "Simulation/lens_ray_cache.h"

#include <cmath>
#include <limits>

namespace nir {

LensRayCache::LensRayCache(const CameraModel& camera) : camera_(camera) {
  tiles_x_ = (camera_.width() + 1 + kTile - 1) / kTile;
  tiles_y_ = (camera_.height() + 1 + kTile - 1) / kTile;
  tiles_.resize(static_cast<std::size_t>(tiles_x_) * tiles_y_);
}

const LensRayCache::Tile& LensRayCache::TileAt(int tx, int ty) {
  auto& slot = tiles_[static_cast<std::size_t>(ty) * tiles_x_ + tx];
  if (!slot) {
    slot = std::make_unique<Tile>();
    slot->xy.assign(2 * kTile * kTile, std::numeric_limits<float>::quiet_NaN());
    for (int j = 0; j < kTile; ++j) {
      for (int i = 0; i < kTile; ++i) {
        const int ci = tx * kTile + i, cj = ty * kTile + j;
        if (ci > camera_.width() || cj > camera_.height()) continue;
        const auto normalized = camera_.PixelToNormalized(Eigen::Vector2d(ci - 0.5, cj - 0.5));
        if (!normalized) continue;
        slot->xy[2 * (j * kTile + i)] = static_cast<float>(normalized->x());
        slot->xy[2 * (j * kTile + i) + 1] = static_cast<float>(normalized->y());
      }
    }
  }
  return *slot;
}

bool LensRayCache::Corner(int i, int j, float* x, float* y) {
  if (i < 0 || j < 0 || i > camera_.width() || j > camera_.height()) return false;
  const Tile& tile = TileAt(i / kTile, j / kTile);
  const int k = 2 * ((j % kTile) * kTile + (i % kTile));
  *x = tile.xy[k];
  *y = tile.xy[k + 1];
  return std::isfinite(*x);
}

bool LensRayCache::PixelSamples(int u, int v, int s, double* xs, double* ys) {
  float x00, y00, x10, y10, x01, y01, x11, y11;
  if (!Corner(u, v, &x00, &y00) || !Corner(u + 1, v, &x10, &y10) || !Corner(u, v + 1, &x01, &y01) ||
      !Corner(u + 1, v + 1, &x11, &y11))
    return false;
  const double inv = 1.0 / s;
  for (int b = 0; b < s; ++b) {
    const double fy = (b + 0.5) * inv;
    // Left and right edges at this sample row, then along the row.
    const double lx = x00 + (x01 - x00) * fy, ly = y00 + (y01 - y00) * fy;
    const double rx = x10 + (x11 - x10) * fy, ry = y10 + (y11 - y10) * fy;
    for (int a = 0; a < s; ++a) {
      const double fx = (a + 0.5) * inv;
      xs[b * s + a] = lx + (rx - lx) * fx;
      ys[b * s + a] = ly + (ry - ly) * fx;
    }
  }
  return true;
}

}  // namespace nir
