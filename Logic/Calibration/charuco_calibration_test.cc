// Stereo calibration from ChArUco boards (ArUco markers: Garrido-Jurado et al., Pattern Recognition
// 2014; OpenCV 4.6 contrib aruco; Zhang 2000 per camera) against independent truth: rendered views of
// the paper rig, including views with part of the board outside the images, against the true rig;
// and the handling of views with too few corners, on exactly projected corners.
#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "Calibration/calibration_target.h"
#include "Calibration/simulated_target.h"
#include "Calibration/stereo_calibration.h"
#include "Geometry/stereo_rig.h"
#include "Simulation/checkerboard_sequence.h"

namespace nir {
namespace {

constexpr const char* kSpec = "charuco:10x7:50:30";  // the size of checkerboard:9x6:50, 54 corners

// Exact projections of the target's corners through the true rig, plus Gaussian noise (all corners,
// ids 0..n-1): the calibration's input without rendering.
std::vector<StereoBoardView> ProjectedCharucoViews(const StereoRig& rig,
                                                   const BoardSequenceOptions& options,
                                                   double sigma_px, unsigned seed) {
  std::mt19937 random(seed);
  std::normal_distribution<float> noise(0.f, static_cast<float>(sigma_px));
  std::vector<StereoBoardView> views;
  const auto poses = SampleBoardPoses(rig, options);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    StereoBoardView view;
    view.name = std::to_string(i);
    const auto left = ProjectBoardCorners(rig.left, options.board, poses[i]);
    const auto right = ProjectBoardCorners(rig.right, options.board, rig.right_from_left * poses[i]);
    for (std::size_t c = 0; c < left.size(); ++c) {
      if (left[c]) {
        view.left.emplace_back(left[c]->x() + noise(random), left[c]->y() + noise(random));
        view.left_ids.push_back(static_cast<int>(c));
      }
      if (right[c]) {
        view.right.emplace_back(right[c]->x() + noise(random), right[c]->y() + noise(random));
        view.right_ids.push_back(static_cast<int>(c));
      }
    }
    views.push_back(view);
  }
  return views;
}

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

  const auto intrinsic_errors = [](const CameraModel& e, const CameraModel& t) {
    std::vector<double> errors = {e.fx() - t.fx(), e.fy() - t.fy(),
                                  e.camera_matrix()(0, 2) - t.camera_matrix()(0, 2),
                                  e.camera_matrix()(1, 2) - t.camera_matrix()(1, 2)};
    for (int i = 0; i < 5; ++i) errors.push_back(e.distortion()[i] - t.distortion()[i]);
    return errors;
  };
  // As in the checkerboard test: within 6 standard deviations of OpenCV's own estimate (cx also
  // within the truth's skew, 0.37 px, which OpenCV's model lacks), and the bound itself tight.
  for (int side = 0; side < 2; ++side) {
    const auto errors = intrinsic_errors(side == 0 ? result.rig.left : result.rig.right,
                                         side == 0 ? truth.left : truth.right);
    const auto& sigma = side == 0 ? result.left_intrinsics_std : result.right_intrinsics_std;
    ASSERT_GE(sigma.size(), 9u);
    for (int i = 0; i < 9; ++i) {
      EXPECT_LT(std::abs(errors[i]), 6.0 * sigma[i] + (i == 2 ? 0.4 : 0.0))
          << (side == 0 ? "left" : "right") << " parameter " << i;
      RecordProperty(std::string(side == 0 ? "left_" : "right_") + std::to_string(i) +
                         "_error_over_sigma",
                     std::to_string(errors[i] / sigma[i]));
    }
    EXPECT_LT(6.0 * sigma[0] / truth.left.fx(), 0.005);
  }

  const Eigen::Isometry3d& estimate = result.rig.right_from_left;
  const double translation_error =
      (estimate.translation() - truth.right_from_left.translation()).norm();
  const double rotation_error_deg =
      Eigen::AngleAxisd(estimate.linear() * truth.right_from_left.linear().transpose()).angle() *
      180.0 / M_PI;
  EXPECT_LT(translation_error, 0.5);
  EXPECT_LT(rotation_error_deg, 0.05);
  RecordProperty("translation_error_mm", std::to_string(translation_error));
  RecordProperty("rotation_error_deg", std::to_string(rotation_error_deg));
  EXPECT_LT(result.rms_left_px, 0.1);
  EXPECT_LT(result.rms_right_px, 0.1);
  EXPECT_LT(result.rms_stereo_px, 0.1);
  EXPECT_LT(result.epipolar_rms_px, 0.1);
}

TEST(StereoCalibration, CharucoViewsWithTooFewCornersAreSkippedWithTheReason) {
  const StereoRig rig = PaperRig();
  const CalibrationTarget target = ParseCalibrationTarget(kSpec);
  BoardSequenceOptions options;
  options.board = SimulatedBoardFor(target);
  options.views = 12;
  options.seed = 11;
  std::vector<StereoBoardView> views = ProjectedCharucoViews(rig, options, 0.05, 3);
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
