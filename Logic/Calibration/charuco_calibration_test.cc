// Stereo calibration from ChArUco boards (ArUco markers: Garrido-Jurado et al., Pattern Recognition
// 2014; OpenCV 4.6 contrib aruco; Zhang 2000 per camera) against independent truth: rendered views of
// the paper rig, including views with part of the board outside the images, against the true rig;
// and the handling of views with too few corners, on exactly projected corners.
#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "Calibration/calibration_target.h"
#include "Testing/calibration_test_support.h"
#include "Simulation/simulated_target.h"
#include "Calibration/stereo_calibration.h"
#include "Geometry/stereo_rig.h"
#include "Simulation/checkerboard_sequence.h"

namespace nir {
namespace {

constexpr const char* kSpec = "charuco:10x7:50:30";  // the size of checkerboard:9x6:50, 54 corners

// Keeps the corners of one side whose ids satisfy `keep`.
void KeepCorners(std::vector<cv::Point2f>* points, std::vector<int>* ids,
                 const std::function<bool(int)>& keep) {
  std::vector<cv::Point2f> kept_points;
  std::vector<int> kept_ids;
  for (std::size_t k = 0; k < ids->size(); ++k) {
    if (!keep((*ids)[k])) continue;
    kept_points.push_back((*points)[k]);
    kept_ids.push_back((*ids)[k]);
  }
  *points = kept_points;
  *ids = kept_ids;
}

// The whole chain on rendered images, in memory (the pytest python_charuco writes and reads the
// sequence): 14 stereo views with the whole board in both images and 2 with part of it outside, of
// the paper rig; detect; calibrate.
TEST(StereoCalibration, RenderedCharucoBoardsReproduceTrueRig) {
  const StereoRig truth = PaperRig();
  const CalibrationTarget target = ParseCalibrationTarget(kSpec);
  BoardSequenceOptions options;
  options.board = SimulatedBoardFor(target);
  options.views = 14;
  options.partial_views = 2;
  options.seed = 42;
  const auto poses = SampleBoardPoses(truth, options);
  ASSERT_EQ(poses.size(), 16u);
  const BoardSequenceRenderer renderer(truth, options);
  std::vector<StereoBoardView> views;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    views.push_back(DetectStereoBoardView(renderer.Render(poses[i], static_cast<int>(i)), target));
  }
  for (std::size_t i = 0; i < 14; ++i) {
    EXPECT_EQ(views[i].left.size(), 54u) << views[i].name;
    EXPECT_EQ(views[i].right.size(), 54u) << views[i].name;
  }
  const StereoCalibrationResult result =
      CalibrateStereo(views, target, cv::Size(truth.left.width(), truth.left.height()));
  EXPECT_EQ(result.views_given, 16);
  EXPECT_EQ(result.views_used, 16);
  // The partly visible views count, in each camera and for the pair, with the corners they show.
  for (std::size_t i = 14; i < 16; ++i) {
    const CalibrationViewReport& view = result.views[i];
    EXPECT_TRUE(view.used) << view.name << ": " << view.dropped_reason;
    EXPECT_GE(view.rms_left_px, 0.0);
    EXPECT_GE(view.rms_right_px, 0.0);
    EXPECT_GE(view.corners_stereo, 12);
    EXPECT_LT(view.corners_stereo, 54);
    EXPECT_LT(view.rms_stereo_px, 0.1) << view.name;
    RecordProperty("partial_view_" + std::to_string(i) + "_corners", view.corners_stereo);
  }
  // Corners seen by one camera only: the intrinsics stay those of the mono step.
  EXPECT_FALSE(result.intrinsics_refined_in_stereo);

  // As in the checkerboard test.
  testing::ExpectIntrinsicsNearTruth(result.rig.left, truth.left, result.left_intrinsics_std, "left");
  testing::ExpectIntrinsicsNearTruth(result.rig.right, truth.right, result.right_intrinsics_std, "right");
  testing::ExpectStereoNearTruth(result, truth);
}

TEST(StereoCalibration, CharucoViewsWithTooFewCornersAreSkippedWithTheReason) {
  const StereoRig rig = PaperRig();
  const CalibrationTarget target = ParseCalibrationTarget(kSpec);
  BoardSequenceOptions options;
  options.board = SimulatedBoardFor(target);
  options.views = 12;
  options.seed = 11;
  std::vector<StereoBoardView> views = testing::ProjectedBoardViews(rig, options, 0.05, 3, true);
  const auto column = [](int id) { return id % 9; };
  const auto row = [](int id) { return id / 9; };
  StereoCalibrationOptions calibration;
  calibration.min_corners = 8;
  // View 2: 6 corners in the left image (fewer than 8): unused on the left, and for the pair.
  KeepCorners(&views[2].left, &views[2].left_ids, [](int id) { return id < 6; });
  // View 5: the right image's 9 corners lie on one row.
  KeepCorners(&views[5].right, &views[5].right_ids, [&](int id) { return row(id) == 3; });
  // View 7: left sees columns 0-4, right columns 5-8: each camera uses it, the pair cannot.
  KeepCorners(&views[7].left, &views[7].left_ids, [&](int id) { return column(id) < 5; });
  KeepCorners(&views[7].right, &views[7].right_ids, [&](int id) { return column(id) >= 5; });
  // View 9: left columns 0-5, right columns 3-8: 18 corners in both, matched by id.
  KeepCorners(&views[9].left, &views[9].left_ids, [&](int id) { return column(id) < 6; });
  KeepCorners(&views[9].right, &views[9].right_ids, [&](int id) { return column(id) >= 3; });

  const StereoCalibrationResult result =
      CalibrateStereo(views, target, cv::Size(1280, 1024), calibration);
  const auto& reports = result.views;
  EXPECT_FALSE(reports[2].found_left);
  EXPECT_TRUE(reports[2].found_right);
  EXPECT_FALSE(reports[2].used);
  EXPECT_NE(reports[2].dropped_reason.find("left image: 6 ChArUco corners, at least 8 needed"),
            std::string::npos)
      << reports[2].dropped_reason;
  EXPECT_GE(reports[2].rms_right_px, 0.0);  // still calibrates the right camera
  EXPECT_FALSE(reports[5].found_right);
  EXPECT_NE(reports[5].dropped_reason.find("right image: 9 ChArUco corners, all near one line"),
            std::string::npos)
      << reports[5].dropped_reason;
  EXPECT_TRUE(reports[7].found_left && reports[7].found_right);
  EXPECT_FALSE(reports[7].used);
  EXPECT_EQ(reports[7].corners_stereo, 0);
  EXPECT_NE(reports[7].dropped_reason.find("seen in both images: 0 ChArUco corners"),
            std::string::npos)
      << reports[7].dropped_reason;
  EXPECT_GE(reports[7].rms_left_px, 0.0);
  EXPECT_GE(reports[7].rms_right_px, 0.0);
  EXPECT_TRUE(reports[9].used);
  EXPECT_EQ(reports[9].corners_stereo, 18);
  EXPECT_EQ(result.views_used, 9);
  EXPECT_EQ(result.views_used_left, 11);
  EXPECT_EQ(result.views_used_right, 11);
  EXPECT_FALSE(result.intrinsics_refined_in_stereo);
  // Matched by id, the pair is consistent: a mismatch would show as pixels of epipolar error.
  EXPECT_LT(result.epipolar_rms_px, 0.1);
  EXPECT_LT(result.rms_stereo_px, 0.1);
  const double translation_error =
      (result.rig.right_from_left.translation() - rig.right_from_left.translation()).norm();
  EXPECT_LT(translation_error, 1.0);

  // Too few views with enough corners in both images: refused, saying so.
  std::vector<StereoBoardView> few = views;
  for (int i : {0, 1, 3, 4}) KeepCorners(&few[i].right, &few[i].right_ids, [](int id) { return id < 5; });
  try {
    CalibrateStereo(few, target, cv::Size(1280, 1024), calibration);
    FAIL() << "calibrated from 5 usable views";
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("only 5 of 12 views show at least 8 ChArUco corners in "
                                         "both images; at least 6 needed"),
              std::string::npos)
        << e.what();
  }
  // Ids must be ascending and in range.
  std::vector<StereoBoardView> bad = views;
  bad[0].left_ids[0] = 54;
  EXPECT_THROW(CalibrateStereo(bad, target, cv::Size(1280, 1024), calibration),
               std::invalid_argument);
}

}  // namespace
}  // namespace nir
