// Pivot calibration against synthetic poses rotating about a known tip (Yaniv 2015's simulation
// protocol): truth is the tip offset and pivot the poses were generated from.
#include "Calibration/pivot_calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "Calibration/pose_input_filter.h"
#include "Calibration/stylus_test_poses.h"
#include "Testing/random_draws.h"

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
    pose.translation() = kPivot - rotation * kTipInTool + testing::DrawVector3(noise, random);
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
  // 3sigma clips the Gaussian tails (a few poses); the others keep every pose at this threshold.
  if (GetParam() == PivotMethod::kIterativeThreeSigma) {
    EXPECT_GE(result.poses_used, 180);
  } else {
    EXPECT_EQ(result.poses_used, 200);
  }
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
  try {
    CalibratePivot(poses, options);
    FAIL() << "accepted 5 poses";
  } catch (const PivotCalibrationError& e) {
    EXPECT_EQ(e.outcome(), CalibrationOutcome::kNotEnoughPoints) << e.what();
  }
}

TEST_P(EveryMethod, RefusesSmallRotationRange) {
  // Tilts within +-5 deg and a 5 deg spin: the largest rotation from the first pose stays below 15.
  const auto poses = PivotingPoses(100, 5.0, 0.05, 5, 2.0);
  PivotOptions options;
  options.method = GetParam();
  try {
    CalibratePivot(poses, options);
    FAIL() << "accepted a rotation range of " << RotationRangeDeg(poses) << " deg";
  } catch (const PivotCalibrationError& e) {
    EXPECT_EQ(e.outcome(), CalibrationOutcome::kNotEnoughVariation) << e.what();
    EXPECT_NE(std::string(e.what()).find("from the first pose"), std::string::npos) << e.what();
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
    EXPECT_EQ(e.outcome(), CalibrationOutcome::kNotEnoughVariation) << e.what();
    EXPECT_NE(std::string(e.what()).find("one axis"), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(PivotCalibration, EveryMethod,
                         ::testing::Values(PivotMethod::kAlgebraicOneStep,
                                           PivotMethod::kAlgebraicTwoStep,
                                           PivotMethod::kSphereFit, PivotMethod::kRansac,
                                           PivotMethod::kIterativeThreeSigma),
                         [](const auto& info) {
                           std::string name = ToString(info.param);
                           name.erase(std::remove(name.begin(), name.end(), '-'), name.end());
                           return name == "3sigma" ? std::string("threesigma") : name;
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

CalibrationOutcome OutcomeOf(const std::vector<Eigen::Isometry3d>& poses,
                             const PivotOptions& options = {}) {
  try {
    CalibratePivot(poses, options);
  } catch (const PivotCalibrationError& e) {
    EXPECT_FALSE(std::string(e.what()).empty());
    return e.outcome();
  }
  return CalibrationOutcome::kSuccess;
}

TEST(PivotCalibration, RansacRefusesWhenNoConsensus) {
  // Two pivots 50 mm apart, 8 poses each: neither reaches the 10 inliers required.
  auto poses = PivotingPoses(16, 30.0, 0.05, 31);
  for (int i = 0; i < 8; ++i) poses[i].translation() += Eigen::Vector3d(50.0, 0.0, 0.0);
  PivotOptions options;
  options.method = PivotMethod::kRansac;
  EXPECT_EQ(OutcomeOf(poses, options), CalibrationOutcome::kNotEnoughPoints);
}

TEST(PivotCalibration, ThreeSigmaRefusesWhenTooFewPosesSurvive) {
  // 12 poses, 2 of them 30 mm off: removing those leaves 10; demanding 11 must refuse.
  auto poses = PivotingPoses(12, 30.0, 0.05, 33);
  poses[0].translation() += Eigen::Vector3d(30.0, 0.0, 0.0);
  poses[6].translation() += Eigen::Vector3d(0.0, -30.0, 0.0);
  PivotOptions options;
  options.method = PivotMethod::kIterativeThreeSigma;
  options.min_poses = 11;
  EXPECT_EQ(OutcomeOf(poses, options), CalibrationOutcome::kNotEnoughPoints);
}

TEST(PivotCalibration, RefusesNonRotationAndNonFinite) {
  auto poses = PivotingPoses(20, 30.0, 0.05, 1);
  poses[3].linear() *= 1.1;
  EXPECT_EQ(OutcomeOf(poses), CalibrationOutcome::kInvalidInput);
  poses = PivotingPoses(20, 30.0, 0.05, 1);
  poses[4].translation().x() = std::nan("");
  EXPECT_EQ(OutcomeOf(poses), CalibrationOutcome::kInvalidInput);
}

TEST(PivotCalibration, RefusesAnErrorAboveTheMaximum) {
  const auto poses = testing::PivotPosesWithMarkerNoise(100, 30.0, 1.0, 41);
  PivotOptions options;
  const PivotResult result = CalibratePivot(poses, options);
  options.max_error_mm = 0.9 * result.mean_distance_mm;
  EXPECT_EQ(OutcomeOf(poses, options), CalibrationOutcome::kHighError);
  options.max_error_mm = 1.1 * result.mean_distance_mm;
  EXPECT_EQ(OutcomeOf(poses, options), CalibrationOutcome::kSuccess);
}

TEST(PivotCalibration, OrientationSpreadIsMeasuredFromTheFirstPose) {
  // IGSIO's NOT_ENOUGH_VARIATION test: first pose in the middle, the others +-10 deg about one axis
  // and +-4 deg about another. Pairwise they span 20 deg, but none is 15 deg from the first.
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 20; ++i) {
    const double a = (i % 2 == 0 ? 1.0 : -1.0) * (i == 0 ? 0.0 : 10.0) * M_PI / 180.0;
    const double b = ((i / 2) % 2 == 0 ? 1.0 : -1.0) * (i == 0 ? 0.0 : 4.0) * M_PI / 180.0;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = (Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()) *
                     Eigen::AngleAxisd(b, Eigen::Vector3d::UnitY())).toRotationMatrix();
    pose.translation() = kPivot - pose.linear() * kTipInTool;
    poses.push_back(pose);
  }
  EXPECT_GT(RotationRangeDeg(poses), 20.0);
  // Hand-derived: a rotation by 10 deg about X then 4 deg about Y turns by
  // 2 acos(cos 5 deg cos 2 deg) = 10.77 deg.
  const double expected =
      2.0 * std::acos(std::cos(5.0 * M_PI / 180.0) * std::cos(2.0 * M_PI / 180.0)) * 180.0 / M_PI;
  EXPECT_NEAR(MaxOrientationDifferenceFromFirstDeg(poses), expected, 1e-9);
  EXPECT_EQ(OutcomeOf(poses), CalibrationOutcome::kNotEnoughVariation);
  PivotOptions lenient;
  lenient.min_orientation_difference_deg = 10.0;
  EXPECT_EQ(OutcomeOf(poses, lenient), CalibrationOutcome::kSuccess);
}

TEST(PivotCalibration, ErrorMeasures) {
  // The three definitions, recomputed from the residuals: RMS over the 3N coordinates
  // (scikit-surgerycalibration), RMS distance, mean distance (SlicerIGT).
  const auto poses = testing::PivotPosesWithMarkerNoise(150, 30.0, 0.5, 43);
  const PivotResult result = CalibratePivot(poses);
  double sum = 0.0, sum_squares = 0.0, sum_coordinates = 0.0;
  for (const auto& pose : poses) {
    const Eigen::Vector3d r = pose * result.tip_in_tool - result.pivot_in_tracker;
    sum += r.norm();
    sum_squares += r.squaredNorm();
    sum_coordinates += r.x() * r.x() + r.y() * r.y() + r.z() * r.z();
  }
  EXPECT_NEAR(result.rms_coordinate_mm, std::sqrt(sum_coordinates / (3.0 * poses.size())), 1e-12);
  EXPECT_NEAR(result.rms_distance_mm, std::sqrt(sum_squares / poses.size()), 1e-12);
  EXPECT_NEAR(result.mean_distance_mm, sum / poses.size(), 1e-12);
  EXPECT_EQ(result.rms_mm, result.rms_distance_mm);
  EXPECT_NEAR(result.rms_distance_mm, std::sqrt(3.0) * result.rms_coordinate_mm, 1e-12);
  // The mean never exceeds the RMS.
  EXPECT_LT(result.mean_distance_mm, result.rms_distance_mm);
}

struct MarkerNoiseCase {
  double sigma_mm;
};

class PivotMarkerNoise : public ::testing::TestWithParam<MarkerNoiseCase> {};

TEST_P(PivotMarkerNoise, TipAndPivotWithinBound) {
  // 200 poses tilted up to 30 deg, each marker seen with noise sigma. The bound is derived from the
  // data, not tuned: the least-squares standard error of the aos tip, s^2 (A^T A)^-1 with s the
  // per-coordinate residual; the tip must lie within 4 of those (a 4-sigma event in 3D is rarer than
  // 1 in 300) and, as a sanity check, within 2 sigma of the truth in absolute terms.
  const MarkerNoiseCase c = GetParam();
  const auto poses = testing::PivotPosesWithMarkerNoise(200, 30.0, c.sigma_mm, 45);
  const int n = static_cast<int>(poses.size());
  Eigen::MatrixXd a(3 * n, 6);
  for (int i = 0; i < n; ++i) {
    a.block<3, 3>(3 * i, 0) = poses[i].linear();
    a.block<3, 3>(3 * i, 3) = -Eigen::Matrix3d::Identity();
  }
  const Eigen::MatrixXd inverse_normal = (a.transpose() * a).inverse();
  for (PivotMethod method : {PivotMethod::kAlgebraicOneStep, PivotMethod::kIterativeThreeSigma,
                             PivotMethod::kRansac}) {
    PivotOptions options;
    options.method = method;
    options.ransac_inlier_threshold_mm = 8.0 * c.sigma_mm;
    const PivotResult result = CalibratePivot(poses, options);
    const double s2 = result.rms_coordinate_mm * result.rms_coordinate_mm * 3.0 * n / (3.0 * n - 6.0);
    const double tip_standard_error = std::sqrt(s2 * inverse_normal.topLeftCorner<3, 3>().trace());
    const double pivot_standard_error = std::sqrt(s2 * inverse_normal.bottomRightCorner<3, 3>().trace());
    SCOPED_TRACE(std::string(ToString(method)) + ": tip standard error " +
                 std::to_string(tip_standard_error) + " mm");
    EXPECT_LT((result.tip_in_tool - testing::kStylusTip).norm(), 4.0 * tip_standard_error);
    EXPECT_LT((result.pivot_in_tracker - testing::kStylusPivot).norm(), 4.0 * pivot_standard_error);
    EXPECT_LT((result.tip_in_tool - testing::kStylusTip).norm(), 2.0 * c.sigma_mm);
    // Per pose the tip scatters by about sigma * 215 / (70 * sqrt(6)) ~ 1.25 sigma per axis (the
    // rotation noise of six markers ~70 mm from their centroid, levered out to the tip).
    EXPECT_GT(result.rms_coordinate_mm, 0.5 * c.sigma_mm);
    EXPECT_LT(result.rms_coordinate_mm, 2.5 * c.sigma_mm);
  }
}

INSTANTIATE_TEST_SUITE_P(PivotCalibration, PivotMarkerNoise,
                         ::testing::Values(MarkerNoiseCase{0.1}, MarkerNoiseCase{1.0}));

TEST(PivotCalibration, TenPercentGrossOutliers) {
  // 10 % of 200 poses slipped 10-20 mm out of the divot (0.1 mm marker noise otherwise): plain aos
  // is pulled off by more than 0.3 mm; IGSIO's 3-sigma removal and RANSAC drop every slipped pose
  // and recover the tip within 2 sigma (0.2 mm), as on clean data (PivotMarkerNoise).
  auto poses = testing::PivotPosesWithMarkerNoise(200, 30.0, 0.1, 47);
  std::mt19937 random(8);
  std::uniform_real_distribution<double> slip(10.0, 20.0), unit(-1.0, 1.0);
  for (int i = 3; i < 200; i += 10) {
    const Eigen::Vector3d direction = testing::DrawVector3(unit, random).normalized();
    poses[i].translation() += slip(random) * direction;
  }
  EXPECT_GT((CalibratePivot(poses).tip_in_tool - testing::kStylusTip).norm(), 0.3);
  for (PivotMethod method : {PivotMethod::kIterativeThreeSigma, PivotMethod::kRansac}) {
    PivotOptions options;
    options.method = method;
    const PivotResult result = CalibratePivot(poses, options);
    EXPECT_LT((result.tip_in_tool - testing::kStylusTip).norm(), 0.2) << ToString(method);
    EXPECT_LT((result.pivot_in_tracker - testing::kStylusPivot).norm(), 0.2) << ToString(method);
    for (int i = 3; i < 200; i += 10) EXPECT_FALSE(result.used[i]) << ToString(method) << " " << i;
    EXPECT_GE(result.poses_used, 170) << ToString(method);
  }
}

TEST(PoseInputFilter, SkipsPosesCloseToTheLastKept) {
  // IGSIO skips a pose that moved under 3 mm OR turned under 5 deg from the last one kept.
  auto pose = [](double x_mm, double angle_deg) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = Eigen::AngleAxisd(angle_deg * M_PI / 180.0, Eigen::Vector3d(1, 1, 0).normalized())
                     .toRotationMatrix();
    p.translation() = Eigen::Vector3d(x_mm, 0.0, 100.0);
    return p;
  };
  const std::vector<Eigen::Isometry3d> poses = {
      pose(0, 0),    // kept: the first
      pose(2, 10),   // 2 mm: skipped
      pose(4, 4),    // 4 deg: skipped
      pose(4, 6),    // 4 mm and 6 deg: kept
      pose(7.5, 11.5),  // 3.5 mm, 5.5 deg from the last kept: kept
      pose(7.5, 20),    // 0 mm: skipped
  };
  EXPECT_EQ(FilterPoses(poses, PivotInputFilter()),
            (std::vector<bool>{true, false, false, true, true, false}));
  // The spin filter ignores position: the steps from the last kept are 10, -6, 2, 7.5 and 8.5 deg,
  // so only the 2 deg one is skipped.
  EXPECT_EQ(FilterPoses(poses, SpinInputFilter()),
            (std::vector<bool>{true, true, true, false, true, true}));
  EXPECT_NEAR(OrientationDifferenceDeg(pose(0, 0), pose(0, 37)), 37.0, 1e-9);
  EXPECT_NEAR(PositionDifferenceMm(pose(0, 0), pose(3, 37)), 3.0, 1e-12);
}

TEST(PivotCalibration, MethodNames) {
  for (const char* name : {"aos", "two-step", "sphere", "ransac", "3sigma"}) {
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
