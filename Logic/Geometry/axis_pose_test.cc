#include "Geometry/axis_pose.h"

#include <gtest/gtest.h>

#include <random>

namespace nir {
namespace {

TEST(AxisPose, RollRuleGivesZAlongTheAxisAndXTowardTheCameras) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 0.5).normalized();
  const Eigen::Matrix3d r = AxisRotation(axis);
  EXPECT_NEAR((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  EXPECT_NEAR((r.col(2) - axis).norm(), 0.0, 1e-12);
  // X is -Z of the tracker with its axial part removed, by hand: (0,0,-1) - (-0.5/|a|) a, normalized.
  const Eigen::Vector3d toward(0, 0, -1);
  const Eigen::Vector3d expected_x = (toward - toward.dot(axis) * axis).normalized();
  EXPECT_NEAR((r.col(0) - expected_x).norm(), 0.0, 1e-12);
  EXPECT_LT(r.col(0).z(), 0.0);
  // Along the tracker's Z the rule takes -Y instead.
  const Eigen::Matrix3d along = AxisRotation(Eigen::Vector3d(0, 0, 1));
  EXPECT_NEAR((along.col(0) - Eigen::Vector3d(0, -1, 0)).norm(), 0.0, 1e-12);
}

TEST(AxisPose, FitRecoversAxisAndPositionOfNoisyCollinearMarkers) {
  const std::vector<Eigen::Vector3d> model = {{0, 0, 0}, {0, 0, 50}, {0, 0, 105}};
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.4, 0.8).normalized();
  const Eigen::Vector3d origin(12, -30, 900);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<Eigen::Vector3d> measured;
  for (const auto& m : model)
    measured.push_back(origin + m.z() * axis + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  const auto fit = TryFitAxisPose(model, measured);
  ASSERT_TRUE(fit);
  const Eigen::Vector3d fitted_axis = fit->target_from_source.linear().col(2);
  EXPECT_LT(std::acos(std::min(1.0, fitted_axis.dot(axis))) * 180.0 / M_PI, 0.2);
  EXPECT_LT((fit->target_from_source.translation() - origin).norm(), 0.2);
  EXPECT_LT(fit->rms_mm, 0.15);
  EXPECT_NEAR((fit->target_from_source.linear() - AxisRotation(fitted_axis)).norm(), 0.0, 1e-12);
  // Exact points give an exact fit.
  std::vector<Eigen::Vector3d> exact;
  for (const auto& m : model) exact.push_back(origin + m.z() * axis);
  const auto exact_fit = TryFitAxisPose(model, exact);
  ASSERT_TRUE(exact_fit);
  EXPECT_LT(exact_fit->rms_mm, 1e-9);
}

TEST(AxisPose, DegenerateInputIsRefusedWithAReason) {
  std::string problem;
  EXPECT_FALSE(TryFitAxisPose({{0, 0, 0}}, {{1, 2, 3}}, {}, &problem));
  EXPECT_NE(problem.find("at least 2"), std::string::npos);
  EXPECT_FALSE(TryFitAxisPose({{0, 0, 5}, {0, 0, 5}}, {{0, 0, 0}, {1, 0, 0}}, {}, &problem));
  EXPECT_NE(problem.find("span"), std::string::npos);
  EXPECT_FALSE(TryFitAxisPose({{0, 0, 0}, {0, 0, 5}}, {{0, 0, NAN}, {1, 0, 0}}, {}, &problem));
  EXPECT_NE(problem.find("not finite"), std::string::npos);
}

TEST(AxisPose, CollinearMarkersAreBroughtOntoZ) {
  const std::vector<Eigen::Vector3d> along_x = {{10, 5, 0}, {60, 5, 0}, {115, 5, 0}};
  const auto file_from_axis = AxisFrameOfCollinear(along_x);
  ASSERT_TRUE(file_from_axis);
  const Eigen::Isometry3d axis_from_file = file_from_axis->inverse();
  const double z[] = {10, 60, 115};
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d p = axis_from_file * along_x[i];
    EXPECT_NEAR(p.head<2>().norm(), 0.0, 1e-9);
    EXPECT_NEAR(p.z(), z[i], 1e-9);  // the origin's foot on the line is (0, 5, 0)
  }
  EXPECT_FALSE(AxisFrameOfCollinear({{0, 0, 0}, {50, 0, 0}, {100, 5, 0}}));
  EXPECT_NEAR(OffLineDistance({{0, 0, 0}, {50, 0, 0}, {100, 5, 0}}), 50.0 * 5.0 / std::hypot(100.0, 5.0) , 1e-9);
}

}  // namespace
}  // namespace nir
