#include "Calibration/axis_pivot_calibration.h"

#include <gtest/gtest.h>

#include <random>

#include "Geometry/axis_pose.h"

namespace nir {
namespace {

// Poses of a needle guide pivoting about its tip 120 mm before its first marker, published with the
// 5-DOF roll rule (the roll carries no information).
std::vector<Eigen::Isometry3d> PivotPoses(const Eigen::Vector3d& pivot, double tip_z, double max_tilt_deg,
                                          double noise_mm, int count) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-max_tilt_deg * M_PI / 180.0, max_tilt_deg * M_PI / 180.0);
  std::normal_distribution<double> noise(0.0, noise_mm);
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d axis =
        (Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitY()) *
         Eigen::Vector3d(0, -1, 0.2).normalized());
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = AxisRotation(axis);
    pose.translation() = pivot - tip_z * axis + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    poses.push_back(pose);
  }
  return poses;
}

TEST(AxisPivotCalibration, FindsTheTipOnTheAxisAndThePivot) {
  const Eigen::Vector3d pivot(30, 40, 800);
  const PivotResult exact = CalibrateAxisPivot(PivotPoses(pivot, -120.0, 30.0, 0.0, 40));
  EXPECT_NEAR(exact.tip_in_tool.z(), -120.0, 1e-6);
  EXPECT_EQ(exact.tip_in_tool.head<2>(), Eigen::Vector2d::Zero());
  EXPECT_NEAR((exact.pivot_in_tracker - pivot).norm(), 0.0, 1e-6);
  EXPECT_LT(exact.rms_mm, 1e-6);
  const PivotResult noisy = CalibrateAxisPivot(PivotPoses(pivot, -120.0, 30.0, 0.1, 200));
  EXPECT_NEAR(noisy.tip_in_tool.z(), -120.0, 0.1);
  EXPECT_LT((noisy.pivot_in_tracker - pivot).norm(), 0.1);
  EXPECT_NEAR(noisy.rms_mm, 0.1 * std::sqrt(3.0), 0.05);  // the noise of the origins, 3 coordinates
}

TEST(AxisPivotCalibration, RefusesTooFewPosesAndTooLittleTurn) {
  try {
    CalibrateAxisPivot(PivotPoses({0, 0, 800}, -120.0, 30.0, 0.0, 5));
    FAIL();
  } catch (const PivotCalibrationError& e) {
    EXPECT_EQ(e.outcome(), CalibrationOutcome::kNotEnoughPoints);
  }
  try {
    CalibrateAxisPivot(PivotPoses({0, 0, 800}, -120.0, 3.0, 0.0, 40));
    FAIL();
  } catch (const PivotCalibrationError& e) {
    EXPECT_EQ(e.outcome(), CalibrationOutcome::kNotEnoughVariation) << e.what();
  }
}

}  // namespace
}  // namespace nir
