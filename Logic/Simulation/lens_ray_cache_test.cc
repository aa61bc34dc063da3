#include "Simulation/lens_ray_cache.h"

#include <gtest/gtest.h>

#include "Geometry/stereo_rig.h"

namespace nir {
namespace {

TEST(LensRayCache, CornersAreTheUndistortedPixelCorners) {
  const StereoRig rig = PaperRig();
  for (const CameraModel* camera : {&rig.left, &rig.right}) {
    LensRayCache cache(*camera);
    for (int j = 0; j <= camera->height(); j += 97) {
      for (int i = 0; i <= camera->width(); i += 83) {
        float x = 0, y = 0;
        const bool has_ray = cache.Corner(i, j, &x, &y);
        const auto expected = camera->PixelToNormalized(Eigen::Vector2d(i - 0.5, j - 0.5));
        ASSERT_EQ(has_ray, expected.has_value()) << i << "," << j;
        if (!has_ray) continue;
        EXPECT_NEAR(x, expected->x(), 1e-7);
        EXPECT_NEAR(y, expected->y(), 1e-7);
      }
    }
    float x, y;
    EXPECT_FALSE(cache.Corner(-1, 0, &x, &y));
    EXPECT_FALSE(cache.Corner(0, camera->height() + 1, &x, &y));
  }
}

TEST(LensRayCache, SubSamplesReprojectInsideTheirPixel) {
  const StereoRig rig = PaperRig();
  LensRayCache cache(rig.right);  // the strongly distorted lens
  const int s = 4;
  std::vector<double> xs(s * s), ys(s * s);
  for (const auto& [u, v] : std::vector<std::pair<int, int>>{{60, 60}, {640, 500}, {1200, 960}, {100, 900}}) {
    ASSERT_TRUE(cache.PixelSamples(u, v, s, xs.data(), ys.data()));
    for (int b = 0; b < s; ++b) {
      for (int a = 0; a < s; ++a) {
        // Sample (a, b) sits at (u - 0.5 + (a + 0.5) / s, v - 0.5 + (b + 0.5) / s) in pixels.
        const Eigen::Vector2d expected(u - 0.5 + (a + 0.5) / s, v - 0.5 + (b + 0.5) / s);
        const Eigen::Vector2d pixel = rig.right.NormalizedToPixel(Eigen::Vector2d(xs[b * s + a], ys[b * s + a]));
        EXPECT_LT((pixel - expected).norm(), 2e-3) << u << "," << v << " sample " << a << "," << b;
      }
    }
  }
  // The paper's right-lens polynomial folds before the image corners: no ray there, nothing drawn.
  EXPECT_FALSE(rig.right.PixelToNormalized(Eigen::Vector2d(-0.5, -0.5)).has_value());
  EXPECT_FALSE(cache.PixelSamples(0, 0, s, xs.data(), ys.data()));
}

}  // namespace
}  // namespace nir
