// Triangulation of known points through the paper's rig: exact without noise, unbiased with noise.
#include "Geometry/triangulation.h"

#include <gtest/gtest.h>

#include <random>
#include "Testing/random_draws.h"

namespace nir {
namespace {

const TriangulationMethod kMethods[] = {TriangulationMethod::kPaperClosedForm, TriangulationMethod::kMidpoint,
                                        TriangulationMethod::kLinear, TriangulationMethod::kOptimal};

struct View {
  Eigen::Vector2d left, right;
};

View Observe(const StereoRig& rig, const Eigen::Vector3d& point) {
  const Eigen::Vector3d in_right = rig.right_from_left * point;
  return {point.head<2>() / point.z(), in_right.head<2>() / in_right.z()};
}

std::vector<Eigen::Vector3d> WorkingVolume(int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> x(-100, 500), y(-300, 300), z(1200, 2000);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < count; ++i) points.emplace_back(x(rng), y(rng), z(rng));
  return points;
}

TEST(Triangulation, EveryMethodIsExactWithoutNoise) {
  const StereoRig rig = PaperRig();
  for (const auto& point : WorkingVolume(500, 1)) {
    const View view = Observe(rig, point);
    for (auto method : kMethods) {
      const TriangulatedPoint t = Triangulate(view.left, view.right, rig.right_from_left, method);
      EXPECT_LT((t.point_left - point).norm(), 1e-6) << ToString(method);
      EXPECT_LT(std::abs(t.epipolar_distance), 1e-12);
      EXPECT_LT(t.ray_gap_mm, 1e-6);
      EXPECT_TRUE(t.in_front);
    }
  }
}

TEST(Triangulation, UnbiasedAndConsistentWithHalfTenthPixelNoise) {
  const StereoRig rig = PaperRig();
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.05);
  const double f = rig.left.focal_px();
  const Eigen::Vector3d point(215.0, 30.0, 1500.0);
  const View view = Observe(rig, point);
  constexpr int kTrials = 4000;
  std::vector<Eigen::Vector3d> sum(4, Eigen::Vector3d::Zero());
  double max_disagreement = 0.0;
  double sum_sq_z = 0.0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const Eigen::Vector2d l = view.left + testing::DrawVector2(noise, rng) / f;
    const Eigen::Vector2d r = view.right + testing::DrawVector2(noise, rng) / f;
    std::vector<Eigen::Vector3d> results;
    for (int m = 0; m < 4; ++m) {
      results.push_back(Triangulate(l, r, rig.right_from_left, kMethods[m]).point_left);
      sum[m] += results.back();
    }
    for (int m = 1; m < 4; ++m) max_disagreement = std::max(max_disagreement, (results[m] - results[3]).norm());
    sum_sq_z += std::pow(results[3].z() - point.z(), 2);
  }
  // Depth noise of this rig: z^2 / (f b) * sigma_disparity ~ 1500^2 / (1751 * 430) * 0.07 px ~ 0.2 mm.
  const double sigma_z = std::sqrt(sum_sq_z / kTrials);
  EXPECT_GT(sigma_z, 0.05);
  EXPECT_LT(sigma_z, 0.5);
  for (int m = 0; m < 4; ++m) {
    const Eigen::Vector3d bias = sum[m] / kTrials - point;
    // Four standard errors of the mean.
    EXPECT_LT(std::abs(bias.z()), 4.0 * sigma_z / std::sqrt(kTrials)) << ToString(kMethods[m]);
    EXPECT_LT(bias.head<2>().norm(), 4.0 * sigma_z / std::sqrt(kTrials)) << ToString(kMethods[m]);
  }
  // With noise well below a pixel, the methods differ far below the noise.
  EXPECT_LT(max_disagreement, 0.5 * sigma_z);
}

TEST(Triangulation, OptimalCorrectionSatisfiesTheEpipolarConstraintAndReportsResiduals) {
  const StereoRig rig = PaperRig();
  const Eigen::Vector3d point(100.0, -50.0, 1300.0);
  View view = Observe(rig, point);
  // Move the right point 2 px off its epipolar line (roughly vertical offset for this rig).
  const double f = rig.right.focal_px();
  view.right.y() += 2.0 / f;
  const TriangulatedPoint t = Triangulate(view.left, view.right, rig.right_from_left, TriangulationMethod::kOptimal);
  EXPECT_NEAR(std::abs(t.epipolar_distance) * f, 2.0, 0.1);
  EXPECT_GT(t.ray_gap_mm, 0.5);
  // The corrected point reprojects within ~1 px (half the offset) of each observation.
  const Eigen::Vector3d in_right = rig.right_from_left * t.point_left;
  const double left_px = (t.point_left.head<2>() / t.point_left.z() - view.left).norm() * f;
  const double right_px = (in_right.head<2>() / in_right.z() - view.right).norm() * f;
  EXPECT_NEAR(left_px + right_px, 2.0, 0.1);
}

TEST(Triangulation, PointsBehindTheCamerasAreFlagged) {
  const StereoRig rig = PaperRig();
  // Rays diverging: right point far to the right of where a finite point would be.
  const TriangulatedPoint t = Triangulate({0.0, 0.0}, {0.3, 0.0}, rig.right_from_left, TriangulationMethod::kMidpoint);
  EXPECT_FALSE(t.in_front);
}

TEST(Triangulation, MethodNames) {
  for (auto method : kMethods) EXPECT_EQ(TriangulationMethodFromString(ToString(method)), method);
  EXPECT_THROW(TriangulationMethodFromString("dlt2"), std::invalid_argument);
}

}  // namespace
}  // namespace nir
