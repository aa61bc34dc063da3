// Stereo calibration from rendered checkerboards with the true rig known (the paper's rig, whose right
// lens has k3 = -10.3): the calibrated rig must reproduce the truth within bounds derived from the
// estimates' own standard deviations, and bad input must be refused with its reason.
#include "Calibration/stereo_calibration.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <random>

#include "Calibration/calibration_target.h"
#include "Testing/calibration_test_support.h"
#include "Sequence/sequence_folder.h"
#include "Simulation/checkerboard_sequence.h"

namespace nir {
namespace {

namespace fs = std::filesystem;

constexpr int kViews = 14;

BoardSequenceOptions TestBoardOptions() {
  BoardSequenceOptions options;
  options.board = Checkerboard{9, 6, 50.0, 50.0};
  options.views = kViews;
  options.seed = 42;
  return options;
}

// Corners projected exactly through the true rig plus Gaussian noise: the calibration's input without
// rendering, for the tests of its logic (outliers, refusals).
std::vector<StereoBoardView> ProjectedViews(const StereoRig& rig, const BoardSequenceOptions& options,
                                            double sigma_px, unsigned seed) {
  return testing::ProjectedBoardViews(rig, options, sigma_px, seed, false);
}

// The whole chain on rendered images: render, write and read the sequence, detect, calibrate. One
// test, because rendering dominates its run time and CTest runs each test in its own process.
TEST(StereoCalibration, RenderedBoardsReproduceTrueRig) {
  const StereoRig truth = PaperRig();
  const fs::path folder = fs::path(NIR_TEST_TMP_DIR) / "stereo_calibration" /
                          ("boards-" + std::to_string(::getpid()));
  fs::remove_all(folder);
  WriteBoardSequence(truth, TestBoardOptions(), folder.string());
  const SequenceReader sequence(folder.string());
  const CalibrationTarget target = ParseCalibrationTarget("checkerboard:9x6:50");
  const std::vector<StereoBoardView> views =
      DetectStereoBoardViews(sequence, target, CornerDetector::kClassic);
  fs::remove_all(folder);
  ASSERT_EQ(views.size(), static_cast<std::size_t>(kViews));
  for (const auto& view : views) {
    EXPECT_EQ(view.left.size(), 54u) << view.name;
    EXPECT_EQ(view.right.size(), 54u) << view.name;
  }
  const StereoCalibrationResult result =
      CalibrateStereo(views, target, cv::Size(truth.left.width(), truth.left.height()));
  EXPECT_EQ(result.views_given, kViews);
  EXPECT_EQ(result.views_used, kViews);
  EXPECT_TRUE(result.intrinsics_refined_in_stereo);

  testing::ExpectIntrinsicsNearTruth(result.rig.left, truth.left, result.left_intrinsics_std, "left");
  testing::ExpectIntrinsicsNearTruth(result.rig.right, truth.right, result.right_intrinsics_std, "right");

  testing::ExpectStereoNearTruth(result, truth);
  EXPECT_GT(result.tilt_spread_deg, 15.0);
  ASSERT_TRUE(result.rig.rms_reprojection_px.has_value());
  EXPECT_DOUBLE_EQ(*result.rig.rms_reprojection_px, result.rms_stereo_px);
}

TEST(StereoCalibration, DropsAndNamesOutlierView) {
  const StereoRig truth = PaperRig();
  std::vector<StereoBoardView> views = ProjectedViews(truth, TestBoardOptions(), 0.05, 1);
  // Shift alternate corners of one view by +-1 px: no board pose explains that.
  for (std::size_t k = 0; k < views[3].right.size(); ++k) {
    views[3].right[k].x += (k % 2 == 0) ? 1.f : -1.f;
  }
  const StereoCalibrationResult result =
      CalibrateStereo(views, ParseCalibrationTarget("checkerboard:9x6:50"), cv::Size(1280, 1024));
  EXPECT_FALSE(result.views[3].used);
  EXPECT_NE(result.views[3].dropped_reason.find("reprojection RMS"), std::string::npos)
      << result.views[3].dropped_reason;
  EXPECT_EQ(result.views_used, kViews - 1);
  EXPECT_LT(result.rms_stereo_px, 0.1);
  for (std::size_t i = 0; i < views.size(); ++i) {
    if (i != 3) EXPECT_TRUE(result.views[i].used) << i;
  }
}

TEST(StereoCalibration, RefusesTooFewViews) {
  const StereoRig truth = PaperRig();
  const std::vector<StereoBoardView> views = ProjectedViews(truth, TestBoardOptions(), 0.05, 2);
  const CalibrationTarget target = ParseCalibrationTarget("checkerboard:9x6:50");
  const std::vector<StereoBoardView> few(views.begin(), views.begin() + 5);
  try {
    CalibrateStereo(few, target, cv::Size(1280, 1024));
    FAIL() << "calibrated from 5 views";
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("at least 6"), std::string::npos) << e.what();
  }
  // Boards missing in one image do not count.
  std::vector<StereoBoardView> one_sided = views;
  for (int i = 0; i < 9; ++i) one_sided[i].right.clear();
  EXPECT_THROW(CalibrateStereo(one_sided, target, cv::Size(1280, 1024)), CalibrationError);
}

TEST(StereoCalibration, RefusesRepeatedPlacement) {
  const StereoRig truth = PaperRig();
  const std::vector<StereoBoardView> views = ProjectedViews(truth, TestBoardOptions(), 0.05, 3);
  std::vector<StereoBoardView> repeated(8, views[0]);
  for (std::size_t i = 0; i < repeated.size(); ++i) repeated[i].name = std::to_string(i);
  try {
    CalibrateStereo(repeated, ParseCalibrationTarget("checkerboard:9x6:50"), cv::Size(1280, 1024));
    FAIL() << "calibrated from one placement repeated";
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("alike"), std::string::npos) << e.what();
  }
}

TEST(StereoCalibration, RefusesParallelBoards) {
  // Zhang's degenerate case: every board parallel to the image plane (moved, never tilted). Corners
  // projected exactly through the true rig (no rendering needed for this refusal).
  const StereoRig rig = PaperRig();
  BoardSequenceOptions options = TestBoardOptions();
  options.views = 8;
  options.min_tilt_deg = 0.0;
  options.max_tilt_deg = 0.0;
  options.max_roll_deg = 0.0;
  options.min_depth_mm = 1600.0;  // nearer, the untilted board does not fit in both images
  const std::vector<StereoBoardView> views = ProjectedViews(rig, options, 0.0, 4);
  try {
    CalibrateStereo(views, ParseCalibrationTarget("checkerboard:9x6:50"), cv::Size(1280, 1024));
    FAIL() << "calibrated from parallel boards";
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("alike"), std::string::npos) << e.what();
  }
}

TEST(CalibrationTarget, ParsesAndRefusesMalformed) {
  const CalibrationTarget target = ParseCalibrationTarget("checkerboard:9x6:40");
  EXPECT_EQ(target.inner_cols, 9);
  EXPECT_EQ(target.inner_rows, 6);
  EXPECT_DOUBLE_EQ(target.square_mm, 40.0);
  EXPECT_EQ(target.ObjectPoints().size(), 54u);
  EXPECT_FLOAT_EQ(target.ObjectPoints()[10].x, 40.f);  // row 1, column 1
  EXPECT_FLOAT_EQ(target.ObjectPoints()[10].y, 40.f);
  EXPECT_DOUBLE_EQ(ParseCalibrationTarget("checkerboard:7x5:22.5").square_mm, 22.5);
  for (const char* bad : {"checkerboard:9x6", "checkerboard:9x6:", "checkerboard:9*6:40",
                          "chessboard:9x6:40", "checkerboard:2x6:40", "checkerboard:9x6:0",
                          "checkerboard:9x6:-4", "checkerboard:9x6:40mm", ""}) {
    EXPECT_THROW(ParseCalibrationTarget(bad), std::invalid_argument) << bad;
  }
  try {
    ParseCalibrationTarget("checkerboard:9x6");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("COLSxROWS"), std::string::npos);
  }
}

}  // namespace
}  // namespace nir
