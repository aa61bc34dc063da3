// Spin calibration against poses spun about a known shaft (stylus_test_poses.h): the truth is the
// shaft the poses were generated from; the tip frame's axes are derived by hand from the
// conventions of IGSIO's vtkIGSIOSpinCalibrationAlgo (-Z along the shaft, X from the tool's X).
#include "Calibration/spin_calibration.h"

#include <gtest/gtest.h>

#include "Calibration/pivot_calibration.h"
#include "Calibration/stylus_test_poses.h"

namespace nir {
namespace {

using testing::AngleDeg;
using testing::kStylusTip;
using testing::SpinPosesWithMarkerNoise;
using testing::StylusShaft;

CalibrationOutcome SpinOutcomeOf(const std::vector<Eigen::Isometry3d>& poses,
                             const SpinOptions& options = {}) {
  try {
    CalibrateSpin(poses, options, kStylusTip);
  } catch (const PivotCalibrationError& e) {
    EXPECT_FALSE(std::string(e.what()).empty());
    return e.outcome();
  }
  return CalibrationOutcome::kSuccess;
}

TEST(SpinCalibration, ExactWithoutNoise) {
  const Eigen::Vector3d shaft = StylusShaft();
  const auto poses = SpinPosesWithMarkerNoise(60, 180.0, 0.0, 1, shaft, kStylusTip);
  const SpinResult result = CalibrateSpin(poses, {}, kStylusTip);
  // The shaft runs from the tip toward the markers: auto-orient must pick +shaft, not -shaft.
  EXPECT_LT(AngleDeg(result.shaft_in_tool, shaft), 1e-6);
  EXPECT_LT(result.error, 1e-7);
  EXPECT_EQ(result.poses_used, 60);
  EXPECT_NEAR(result.orientation_difference_deg, 180.0, 1e-6);
  const Eigen::Isometry3d& frame = result.tool_from_tip;
  EXPECT_LT((frame.translation() - kStylusTip).norm(), 1e-12);
  EXPECT_LT(((frame.linear() * Eigen::Vector3d(0, 0, -1)) - shaft).norm(), 1e-8);
  // X: the tool's X with its shaft component removed (the shaft is 70+ deg from the tool's X).
  const Eigen::Vector3d x =
      (Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(shaft) * shaft).normalized();
  EXPECT_LT((frame.linear().col(0) - x).norm(), 1e-8);
  EXPECT_NEAR(frame.linear().determinant(), 1.0, 1e-12);
  EXPECT_LT((frame.linear().transpose() * frame.linear() - Eigen::Matrix3d::Identity()).norm(),
            1e-12);
  // The tip frame maps its origin onto the tip and +Z points from the markers' side to the tip.
  EXPECT_GT(frame.linear().col(2).dot(kStylusTip), 0.0);
}

TEST(SpinCalibration, AutoOrientChoosesTheSignFromTheTip) {
  // Spinning the other way round gives the same axis; only the tip decides the sign.
  const Eigen::Vector3d shaft = StylusShaft();
  auto poses = SpinPosesWithMarkerNoise(40, 120.0, 0.0, 2, shaft, kStylusTip);
  std::reverse(poses.begin(), poses.end());
  EXPECT_LT(AngleDeg(CalibrateSpin(poses, {}, kStylusTip).shaft_in_tool, shaft), 1e-6);
  // A tip on the other side of the origin reverses the shaft.
  EXPECT_LT(AngleDeg(CalibrateSpin(poses, {}, Eigen::Vector3d(-kStylusTip)).shaft_in_tool, -shaft),
            1e-6);
}

struct NoiseCase {
  double sigma_mm;
  double bound_deg;
};

class SpinNoise : public ::testing::TestWithParam<NoiseCase> {};

TEST_P(SpinNoise, ShaftWithinBound) {
  // 200 poses over 360 deg (1.8 deg steps). A marker noise of sigma on six markers about 70 mm from
  // the centroid tilts each pose by about sigma / (70 mm * sqrt(6)) rad across the shaft, i.e. 0.033
  // deg at 0.1 mm; a step's axis then tilts by roughly that over the step angle (1.8 deg), about 1
  // deg per step at 0.1 mm, averaged over 199 steps to ~0.1 deg. Bounds: 0.5 deg at 0.1 mm, 5 deg at
  // 1 mm. The error figure grows with the noise: at least sigma-proportional.
  const NoiseCase c = GetParam();
  const Eigen::Vector3d shaft = StylusShaft();
  const auto poses = SpinPosesWithMarkerNoise(200, 360.0, c.sigma_mm, 11, shaft, kStylusTip);
  const SpinResult result = CalibrateSpin(poses, {}, kStylusTip);
  EXPECT_LT(AngleDeg(result.shaft_in_tool, shaft), c.bound_deg);
  EXPECT_GT(result.error, 1e-4 * c.sigma_mm);
  EXPECT_LT(result.error_deg, 10.0 * c.sigma_mm);
}

INSTANTIATE_TEST_SUITE_P(SpinCalibration, SpinNoise,
                         ::testing::Values(NoiseCase{0.1, 0.5}, NoiseCase{1.0, 5.0}));

TEST(SpinCalibration, Refusals) {
  const Eigen::Vector3d shaft = StylusShaft();
  EXPECT_EQ(SpinOutcomeOf(SpinPosesWithMarkerNoise(9, 180.0, 0.0, 3, shaft, kStylusTip)),
            CalibrationOutcome::kNotEnoughPoints);
  EXPECT_EQ(SpinOutcomeOf(SpinPosesWithMarkerNoise(30, 14.0, 0.0, 3, shaft, kStylusTip)),
            CalibrationOutcome::kNotEnoughVariation);
  EXPECT_EQ(SpinOutcomeOf(SpinPosesWithMarkerNoise(30, 16.0, 0.0, 3, shaft, kStylusTip)),
            CalibrationOutcome::kSuccess);
  auto poses = SpinPosesWithMarkerNoise(30, 90.0, 0.0, 3, shaft, kStylusTip);
  poses[5].linear()(0, 0) = std::nan("");
  EXPECT_EQ(SpinOutcomeOf(poses), CalibrationOutcome::kInvalidInput);
  SpinOptions strict;
  strict.max_error = 1e-5;
  const auto noisy = SpinPosesWithMarkerNoise(50, 180.0, 1.0, 3, shaft, kStylusTip);
  EXPECT_EQ(SpinOutcomeOf(noisy, strict), CalibrationOutcome::kHighError);
  strict.max_error = 1.0;
  EXPECT_EQ(SpinOutcomeOf(noisy, strict), CalibrationOutcome::kSuccess);
}

TEST(SpinCalibration, FlipTurnsTheShaftAboutTheSecondaryAxis) {
  Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();
  frame.linear() = TipRotationFromShaft(StylusShaft());
  frame.translation() = kStylusTip;
  const Eigen::Isometry3d flipped = FlipShaftDirection(frame);
  EXPECT_LT((flipped.translation() - kStylusTip).norm(), 1e-12);
  EXPECT_LT((flipped.linear().col(2) + frame.linear().col(2)).norm(), 1e-12);  // Z reversed
  EXPECT_LT((flipped.linear().col(0) - frame.linear().col(0)).norm(), 1e-12);  // about X
  EXPECT_LT((FlipShaftDirection(flipped).matrix() - frame.matrix()).norm(), 1e-12);
  // Auto-orient undoes a wrong sign and leaves a right one.
  bool was_flipped = false;
  EXPECT_LT((AutoOrientShaft(flipped, &was_flipped).matrix() - frame.matrix()).norm(), 1e-12);
  EXPECT_TRUE(was_flipped);
  EXPECT_LT((AutoOrientShaft(frame, &was_flipped).matrix() - frame.matrix()).norm(), 1e-12);
  EXPECT_FALSE(was_flipped);
}

TEST(SpinCalibration, ShaftNearTheToolXTakesTheToolYAsSecondaryAxis) {
  // 15 deg from the tool's X (within IGSIO's 20 deg): X of the tip frame comes from the tool's Y.
  const Eigen::Vector3d shaft =
      Eigen::AngleAxisd(15.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()) * Eigen::Vector3d::UnitX();
  const Eigen::Matrix3d r = TipRotationFromShaft(shaft);
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  EXPECT_LT((r.col(0) - (y - y.dot(shaft) * shaft).normalized()).norm(), 1e-12);
  EXPECT_LT((r.col(2) + shaft).norm(), 1e-12);
  // Flipping turns about the tip frame's Y then: X and Z reverse.
  Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();
  frame.linear() = r;
  const Eigen::Isometry3d flipped = FlipShaftDirection(frame);
  EXPECT_LT((flipped.linear().col(1) - r.col(1)).norm(), 1e-12);
  EXPECT_LT((flipped.linear().col(2) + r.col(2)).norm(), 1e-12);
  // At 25 deg the tool's X is used.
  const Eigen::Vector3d shaft25 =
      Eigen::AngleAxisd(25.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()) * Eigen::Vector3d::UnitX();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  EXPECT_LT((TipRotationFromShaft(shaft25).col(0) - (x - x.dot(shaft25) * shaft25).normalized())
                .norm(),
            1e-12);
}

TEST(SpinCalibration, SnapRotationPicksTheNearestToolAxis) {
  // A shaft 3 deg off the tool's -Y, with noise: snapped exactly onto -Y (sign from the tip at +Y).
  const Eigen::Vector3d shaft =
      Eigen::AngleAxisd(3.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()) * -Eigen::Vector3d::UnitY();
  const Eigen::Vector3d tip(0.0, 150.0, 0.0);
  const auto poses = SpinPosesWithMarkerNoise(100, 270.0, 0.1, 5, shaft, tip);
  SpinOptions options;
  options.snap_rotation = true;
  const SpinResult result = CalibrateSpin(poses, options, tip);
  EXPECT_LT((result.shaft_in_tool - -Eigen::Vector3d::UnitY()).norm(), 1e-12);
}

TEST(SpinCalibration, OutcomeNamesAndMessages) {
  EXPECT_STREQ(ToString(CalibrationOutcome::kNotEnoughVariation), "not_enough_variation");
  EXPECT_EQ(OutcomeMessage(CalibrationOutcome::kNotEnoughVariation),
            "Couldn't perform calibration; not enough variation");
  EXPECT_EQ(OutcomeMessage(CalibrationOutcome::kNotEnoughPoints),
            "Couldn't perform calibration; not enough points");
  EXPECT_EQ(OutcomeMessage(CalibrationOutcome::kHighError),
            "Couldn't perform calibration; error is too high");
  EXPECT_EQ(OutcomeMessage(CalibrationOutcome::kSuccess), "");
  EXPECT_EQ(OutcomeMessage(CalibrationOutcome::kNotStarted), "");
}

}  // namespace
}  // namespace nir
