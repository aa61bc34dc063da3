// Rigid fit recovers random motions, never returns a reflection, refuses degenerate input.
#include "Geometry/rigid_fit.h"

#include <gtest/gtest.h>

#include <optional>
#include <string>

#include <random>
#include "Testing/random_draws.h"

namespace nir {
namespace {

Eigen::Isometry3d RandomMotion(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector4d wxyz = testing::DrawVector4(n, rng);
  Eigen::Quaterniond q(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
  q.normalize();
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.linear() = q.toRotationMatrix();
  m.translation() = testing::DrawVector3(n, rng) * 500.0;
  return m;
}

TEST(RigidFit, RecoversRandomMotionsExactly) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-80, 80);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Isometry3d truth = RandomMotion(rng);
    std::vector<Eigen::Vector3d> source, target;
    for (int i = 0; i < 3 + trial % 6; ++i) {
      source.push_back(testing::DrawVector3(u, rng));
      target.push_back(truth * source.back());
    }
    const RigidFitResult fit = FitRigid(source, target);
    EXPECT_LT((fit.target_from_source.matrix() - truth.matrix()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT(fit.rms_mm, 1e-9);
    EXPECT_NEAR(fit.target_from_source.linear().determinant(), 1.0, 1e-12);
  }
}

TEST(RigidFit, MirroredTargetGivesARotationWithLargeResidual) {
  std::vector<Eigen::Vector3d> source = {{0, 0, 0}, {100, 0, 0}, {0, 60, 0}, {0, 0, 40}};
  std::vector<Eigen::Vector3d> target;
  for (auto p : source) target.emplace_back(-p.x(), p.y(), p.z());  // a reflection
  const RigidFitResult fit = FitRigid(source, target);
  EXPECT_NEAR(fit.target_from_source.linear().determinant(), 1.0, 1e-12);
  EXPECT_GT(fit.rms_mm, 5.0);
}

TEST(RigidFit, WeightsDownweightAnOutlier) {
  std::mt19937 rng(5);
  const Eigen::Isometry3d truth = RandomMotion(rng);
  std::vector<Eigen::Vector3d> source = {{0, 0, 0}, {70, 0, 0}, {0, 70, 0}, {-70, 0, 0}, {20, 40, 10}};
  std::vector<Eigen::Vector3d> target;
  for (auto p : source) target.push_back(truth * p);
  target[4] += Eigen::Vector3d(5, 0, 0);
  const RigidFitResult weighted = FitRigid(source, target, {1, 1, 1, 1, 0});
  EXPECT_LT((weighted.target_from_source.matrix() - truth.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_NEAR(weighted.residuals[4], 5.0, 1e-9);
  const RigidFitResult plain = FitRigid(source, target);
  EXPECT_GT(plain.rms_mm, 1.0);
}

TEST(RigidFit, RefusesDegenerateInput) {
  const std::vector<Eigen::Vector3d> collinear = {{0, 0, 0}, {10, 0, 0}, {20, 0, 0}, {35, 0, 0}};
  EXPECT_THROW(FitRigid(collinear, collinear), std::invalid_argument);
  const std::vector<Eigen::Vector3d> two = {{0, 0, 0}, {10, 0, 0}};
  EXPECT_THROW(FitRigid(two, two), std::invalid_argument);
  const std::vector<Eigen::Vector3d> triangle = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}};
  const std::vector<Eigen::Vector3d> coincident = {{1, 1, 1}, {1, 1, 1}, {1, 1, 1}};
  EXPECT_THROW(FitRigid(triangle, coincident), std::invalid_argument);
  std::vector<Eigen::Vector3d> nan = triangle;
  nan[1].x() = std::nan("");
  EXPECT_THROW(FitRigid(triangle, nan), std::invalid_argument);
  EXPECT_THROW(FitRigid(triangle, two), std::invalid_argument);
  EXPECT_THROW(FitRigid(triangle, triangle, {1, 1}), std::invalid_argument);
  EXPECT_THROW(FitRigid(triangle, triangle, {1, 1, -1}), std::invalid_argument);
  EXPECT_THROW(FitRigid(triangle, triangle, {1, 1, 0}), std::invalid_argument);
}

// The per-frame form: no fit instead of an exception, and the same reason FitRigid throws.
TEST(RigidFit, TryFitRigidIsEmptyOnDegenerateInputAndAgreesOtherwise) {
  const std::vector<Eigen::Vector3d> collinear = {{0, 0, 0}, {10, 0, 0}, {20, 0, 0}, {35, 0, 0}};
  std::string problem;
  EXPECT_FALSE(TryFitRigid(collinear, collinear, {}, &problem));
  EXPECT_EQ(problem, "rigid fit: source points are collinear or coincident");
  const std::vector<Eigen::Vector3d> two = {{0, 0, 0}, {10, 0, 0}};
  EXPECT_FALSE(TryFitRigid(two, two));
  const std::vector<Eigen::Vector3d> triangle = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}};
  EXPECT_FALSE(TryFitRigid(triangle, triangle, {1, 1, 0}));
  EXPECT_FALSE(TryFitRigidTriangle({triangle[0], triangle[1], triangle[2]},
                                   {collinear[0], collinear[1], collinear[2]}, &problem));
  EXPECT_EQ(problem, "rigid fit: target points are collinear or coincident");

  // A known motion: 90 degrees about z, then 5 mm along x.
  std::vector<Eigen::Vector3d> moved;
  for (const Eigen::Vector3d& p : triangle) moved.emplace_back(5.0 - p.y(), p.x(), p.z());
  const std::optional<RigidFitResult> fit = TryFitRigid(triangle, moved);
  ASSERT_TRUE(fit);
  EXPECT_TRUE(fit->target_from_source.isApprox(FitRigid(triangle, moved).target_from_source, 1e-12));
  EXPECT_NEAR((fit->target_from_source * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(5, 1, 0)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(fit->rms_mm, 0.0, 1e-9);
}

}  // namespace
}  // namespace nir

namespace nir {
namespace {

// The closed form for three points is the least-squares solution: it agrees with the SVD fit on noisy
// triangles in any pose, including half turns and triangles seen from behind.
TEST(RigidFitTriangle, EqualsTheSvdFitOnNoisyTriangles) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> coordinate(-60.0, 60.0);
  std::normal_distribution<double> noise(0.0, 0.5);
  for (int trial = 0; trial < 500; ++trial) {
    const Eigen::Isometry3d motion = RandomMotion(rng);
    std::array<Eigen::Vector3d, 3> source, target;
    for (int i = 0; i < 3; ++i) {
      source[i] = testing::DrawVector3(coordinate, rng);
      target[i] = motion * source[i] + testing::DrawVector3(noise, rng);
    }
    if (trial % 50 == 0) {  // a half turn about the triangle's normal, and one about an in-plane axis
      Eigen::Isometry3d half = Eigen::Isometry3d::Identity();
      const Eigen::Vector3d axis = trial % 100 == 0
                                       ? (source[1] - source[0]).cross(source[2] - source[0]).normalized()
                                       : (source[1] - source[0]).normalized();
      half.linear() = Eigen::AngleAxisd(M_PI, axis).toRotationMatrix();
      for (int i = 0; i < 3; ++i) target[i] = half * source[i];
    }
    const RigidFitResult svd = FitRigid({source.begin(), source.end()}, {target.begin(), target.end()});
    const RigidFitResult closed = FitRigidTriangle(source, target);
    EXPECT_TRUE(closed.target_from_source.isApprox(svd.target_from_source, 1e-9)) << "trial " << trial;
    EXPECT_NEAR(closed.rms_mm, svd.rms_mm, 1e-9);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(closed.residuals[i], svd.residuals[i], 1e-9);
  }
}

TEST(RigidFitTriangle, RefusesDegenerateTriangles) {
  const std::array<Eigen::Vector3d, 3> good = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(10, 0, 0),
                                               Eigen::Vector3d(0, 10, 0)};
  const std::array<Eigen::Vector3d, 3> line = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(10, 0, 0),
                                               Eigen::Vector3d(20, 0, 0)};
  std::array<Eigen::Vector3d, 3> nan = good;
  nan[1].x() = std::nan("");
  EXPECT_THROW(FitRigidTriangle(line, good), std::invalid_argument);
  EXPECT_THROW(FitRigidTriangle(good, line), std::invalid_argument);
  EXPECT_THROW(FitRigidTriangle(good, nan), std::invalid_argument);
  EXPECT_NO_THROW(FitRigidTriangle(good, good));
}

}  // namespace
}  // namespace nir
