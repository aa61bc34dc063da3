// Pivot calibration against synthetic poses rotating about a known tip (Yaniv 2015's simulation
// protocol): truth is the tip offset and pivot the poses were generated from.
#include "Calibration/pivot_calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace nir {
namespace {

const Eigen::Vector3d kTipInTool(0.0, 214.14, -13.77);  // the paper's stylus tip
const Eigen::Vector3d kPivot(30.0, -20.0, 1400.0);      // 1.4 m in front of the left camera

// Poses of a tool pivoting about its tip: tilted up to max_tilt_deg from a nominal pose about random
// axes in the plane perpendicular to the shaft (and spun about the shaft by up to spin_deg), with
// each pose's translation perturbed by isotropic Gaussian noise of sigma_mm per axis (the tracker's
// position noise at the tool origin).
std::vector<Eigen::Isometry3d> PivotingPoses(int count, double max_tilt_deg, double sigma_mm,
                                             std::uint32_t seed, double spin_deg = 30.0,
                                             bool single_axis = false) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, sigma_mm);
  // Nominal: the shaft (tool origin -> tip) points away from the cameras and down.
  const Eigen::Matrix3d nominal =
      (Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ())).toRotationMatrix();
  const Eigen::Vector3d shaft = (nominal * kTipInTool).normalized();
  const Eigen::Vector3d across = shaft.unitOrthogonal();
  const Eigen::Vector3d across2 = shaft.cross(across);
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < count; ++i) {
    const double angle = unit(random) * M_PI;
    const Eigen::Vector3d axis =
        single_axis ? across : (std::cos(angle) * across + std::sin(angle) * across2);
    const double tilt = (single_axis ? unit(random) : std::abs(unit(random))) * max_tilt_deg;
    const Eigen::Matrix3d rotation =
        Eigen::AngleAxisd(tilt * M_PI / 180.0, axis).toRotationMatrix() *
        Eigen::AngleAxisd(single_axis ? 0.0 : unit(random) * spin_deg * M_PI / 180.0, shaft)
            .toRotationMatrix() *
        nominal;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = rotation;
    // The tip stays at the pivot: R p_tool + t = p_pivot.
    pose.translation() = kPivot - rotation * kTipInTool +
                         Eigen::Vector3d(noise(random), noise(random), noise(random));
    poses.push_back(pose);
  }
  return poses;
}

class EveryMethod : public ::testing::TestWithParam<PivotMethod> {};

TEST_P(EveryMethod, RecoversTipAndPivotWithinNoiseBound) {
  // Noise 0.1 mm per axis, 200 poses, tilts to 30 deg. For aos the tip error along a direction scales
  // as sigma / (sqrt(n) * rotation spread): with a spread of ~0.3 rad and n = 200 that is ~0.02 mm;
  // the bound below is 0.15 mm, which still fails for any bias (a wrong sign, a missing term).
  const double sigma = 0.1;
  const auto poses = PivotingPoses(200, 30.0, sigma, 7);
  PivotOptions options;
  options.method = GetParam();
  const PivotResult result = CalibratePivot(poses, options);
  EXPECT_LT((result.tip_in_tool - kTipInTool).norm(), 0.15) << result.tip_in_tool.transpose();
  EXPECT_LT((result.pivot_in_tracker - kPivot).norm(), 0.15) << result.pivot_in_tracker.transpose();
  // Residual of 3D isotropic noise: RMS sqrt(3) sigma less the 6 fitted degrees of freedom.
  EXPECT_NEAR(result.rms_mm, std::sqrt(3.0) * sigma, 0.3 * sigma);
  EXPECT_EQ(result.poses_given, 200);
  EXPECT_EQ(result.poses_used, 200);
  EXPECT_GT(result.rotation_range_deg, 30.0);
  EXPECT_EQ(result.residuals_mm.size(), 200u);
}

TEST_P(EveryMethod, ExactWithoutNoise) {
  const auto poses = PivotingPoses(30, 25.0, 0.0, 3);
  PivotOptions options;
  options.method = GetParam();
  const PivotResult result = CalibratePivot(poses, options);
  EXPECT_LT((result.tip_in_tool - kTipInTool).norm(), 1e-6);
  EXPECT_LT((result.pivot_in_tracker - kPivot).norm(), 1e-6);
  EXPECT_LT(result.rms_mm, 1e-6);
}

TEST_P(EveryMethod, RefusesTooFewPoses) {
  const auto poses = PivotingPoses(5, 30.0, 0.05, 11);
  PivotOptions options;
  options.method = GetParam();
  EXPECT_THROW(CalibratePivot(poses, options), PivotCalibrationError);
}

TEST_P(EveryMethod, RefusesSmallRotationRange) {
  // Tilts within +-5 deg and a 5 deg spin: the largest pairwise rotation stays below 15 deg.
  const auto poses = PivotingPoses(100, 5.0, 0.05, 5, 2.0);
  PivotOptions options;
  options.method = GetParam();
  try {
    CalibratePivot(poses, options);
    FAIL() << "accepted a rotation range of " << RotationRangeDeg(poses) << " deg";
  } catch (const PivotCalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("rotation range"), std::string::npos) << e.what();
  }
}

TEST_P(EveryMethod, RefusesRotationAboutOneAxis) {
  // Swinging in one plane only: the tip is undetermined along the swing axis.
  const auto poses = PivotingPoses(100, 40.0, 0.05, 9, 0.0, /*single_axis=*/true);
  EXPECT_GT(RotationRangeDeg(poses), 40.0);
  EXPECT_LT(WeakestRotationSpreadDeg(poses), 1e-6);
  PivotOptions options;
  options.method = GetParam();
  try {
    CalibratePivot(poses, options);
    FAIL() << "accepted single-axis rotation";
  } catch (const PivotCalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("one axis"), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(PivotCalibration, EveryMethod,
                         ::testing::Values(PivotMethod::kAlgebraicOneStep,
                                           PivotMethod::kAlgebraicTwoStep,
                                           PivotMethod::kSphereFit, PivotMethod::kRansac),
                         [](const auto& info) {
                           std::string name = ToString(info.param);
                           name.erase(std::remove(name.begin(), name.end(), '-'), name.end());
                           return name;
                         });

TEST(PivotCalibration, OutliersBreakAosButNotRansac) {
  auto poses = PivotingPoses(100, 30.0, 0.1, 21);
  // 20 % of the poses are gross outliers: the tool slipped out of the divot by 10-20 mm.
  std::mt19937 random(4);
  std::uniform_real_distribution<double> slip(10.0, 20.0);
  for (int i = 0; i < 100; i += 5) {
    poses[i].translation() += slip(random) * Eigen::Vector3d(1.0, 0.5, -0.3).normalized();
  }
  PivotOptions aos;
  aos.method = PivotMethod::kAlgebraicOneStep;
  const PivotResult plain = CalibratePivot(poses, aos);
  EXPECT_GT((plain.pivot_in_tracker - kPivot).norm(), 1.0);

  PivotOptions ransac;
  ransac.method = PivotMethod::kRansac;
  ransac.ransac_inlier_threshold_mm = 0.6;  // 3.5 sigma of the 3D residual (sqrt(3) * 0.1 mm)
  const PivotResult robust = CalibratePivot(poses, ransac);
  EXPECT_LT((robust.tip_in_tool - kTipInTool).norm(), 0.2);
  EXPECT_LT((robust.pivot_in_tracker - kPivot).norm(), 0.2);
  EXPECT_LT(robust.rms_mm, 0.3);
  for (int i = 0; i < 100; i += 5) EXPECT_FALSE(robust.used[i]) << "outlier " << i << " kept";
  EXPECT_GE(robust.poses_used, 75);
  EXPECT_LE(robust.poses_used, 80);
}

TEST(PivotCalibration, RansacRefusesWhenNoConsensus) {
  // Two pivots 50 mm apart, 8 poses each: neither reaches the 10 inliers required.
  auto poses = PivotingPoses(16, 30.0, 0.05, 31);
  for (int i = 0; i < 8; ++i) poses[i].translation() += Eigen::Vector3d(50.0, 0.0, 0.0);
  PivotOptions options;
  options.method = PivotMethod::kRansac;
  EXPECT_THROW(CalibratePivot(poses, options), PivotCalibrationError);
}

TEST(PivotCalibration, RefusesNonRotationAndNonFinite) {
  auto poses = PivotingPoses(20, 30.0, 0.05, 1);
  poses[3].linear() *= 1.1;
  EXPECT_THROW(CalibratePivot(poses), PivotCalibrationError);
  poses = PivotingPoses(20, 30.0, 0.05, 1);
  poses[4].translation().x() = std::nan("");
  EXPECT_THROW(CalibratePivot(poses), PivotCalibrationError);
}

TEST(PivotCalibration, MethodNames) {
  for (const char* name : {"aos", "two-step", "sphere", "ransac"}) {
    EXPECT_STREQ(ToString(PivotMethodFromString(name)), name);
  }
  EXPECT_THROW(PivotMethodFromString("lsq"), std::invalid_argument);
}

TEST(PivotCalibration, RotationRangeOfKnownPair) {
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
  b.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  EXPECT_NEAR(RotationRangeDeg({a, b}), 0.5 * 180.0 / M_PI, 1e-9);
}

}  // namespace
}  // namespace nir
