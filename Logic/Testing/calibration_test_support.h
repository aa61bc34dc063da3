// Shared by the calibration tests (checkerboard and ChArUco): corners projected exactly through a rig
// as calibration input without rendering, and the checks of a calibration against the true rig.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "Calibration/stereo_calibration.h"
#include "Geometry/stereo_rig.h"
#include "Simulation/checkerboard_sequence.h"

namespace nir::testing {

// Exact projections of the board's corners in each sampled pose, plus Gaussian noise. With ids, the
// corners each camera sees are listed with their ids (ChArUco); without, every corner must project
// and their order is the id (checkerboard).
inline std::vector<StereoBoardView> ProjectedBoardViews(const StereoRig& rig, const BoardSequenceOptions& options,
                                                        double sigma_px, unsigned seed, bool with_ids) {
  std::mt19937 random(seed);
  std::normal_distribution<float> noise(0.f, static_cast<float>(sigma_px));
  std::vector<StereoBoardView> views;
  const auto poses = SampleBoardPoses(rig, options);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    StereoBoardView view;
    view.name = std::to_string(i);
    const auto left = ProjectBoardCorners(rig.left, options.board, poses[i]);
    const auto right = ProjectBoardCorners(rig.right, options.board, rig.right_from_left * poses[i]);
    auto add = [&](const auto& projected, std::vector<cv::Point2f>* points, std::vector<int>* ids) {
      for (std::size_t c = 0; c < projected.size(); ++c) {
        if (!with_ids || projected[c]) points->emplace_back(projected[c].value().x() + noise(random),
                                                            projected[c].value().y() + noise(random));
        if (with_ids && projected[c]) ids->push_back(static_cast<int>(c));
      }
    };
    add(left, &view.left, &view.left_ids);
    add(right, &view.right, &view.right_ids);
    views.push_back(view);
  }
  return views;
}

// Within 6 standard deviations of the mono estimate (which the stereo refinement only tightens), plus
// the truth's skew (0.37 px) that OpenCV's model does not have, as an absolute floor on cx; and the
// bound itself tight (6 sigma of the focal length below 0.5 %).
inline void ExpectIntrinsicsNearTruth(const CameraModel& estimate, const CameraModel& truth,
                                      const std::vector<double>& sigma, const std::string& side) {
  ASSERT_GE(sigma.size(), 9u);
  const double k = 6.0;
  EXPECT_NEAR(estimate.fx(), truth.fx(), k * sigma[0]) << side;
  EXPECT_NEAR(estimate.fy(), truth.fy(), k * sigma[1]) << side;
  EXPECT_NEAR(estimate.camera_matrix()(0, 2), truth.camera_matrix()(0, 2), k * sigma[2] + 0.4) << side;
  EXPECT_NEAR(estimate.camera_matrix()(1, 2), truth.camera_matrix()(1, 2), k * sigma[3]) << side;
  const auto& d = estimate.distortion();
  const auto& t = truth.distortion();
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(d[i], t[i], k * sigma[4 + i]) << side << " coefficient " << i;  // k1 k2 p1 p2 k3
  EXPECT_LT(k * sigma[0] / truth.fx(), 0.005) << side;
  for (int i = 0; i < 9; ++i) {
    const double e = i < 4 ? (i == 0 ? estimate.fx() - truth.fx()
                              : i == 1 ? estimate.fy() - truth.fy()
                                       : estimate.camera_matrix()(i - 2, 2) - truth.camera_matrix()(i - 2, 2))
                           : d[i - 4] - t[i - 4];
    ::testing::Test::RecordProperty(side + "_" + std::to_string(i) + "_error_over_sigma",
                                    std::to_string(e / sigma[i]));
  }
}

// Baseline within 0.5 mm and rotation within 0.05 deg of the truth; every reprojection RMS and the
// epipolar RMS below 0.1 px (corner localisation in the renders is a few hundredths of a pixel; a model
// error, wrong distortion or corner order, shows up as tenths).
inline void ExpectStereoNearTruth(const StereoCalibrationResult& result, const StereoRig& truth) {
  const Eigen::Isometry3d& estimate = result.rig.right_from_left;
  const double translation_error = (estimate.translation() - truth.right_from_left.translation()).norm();
  const double rotation_error_deg =
      Eigen::AngleAxisd(estimate.linear() * truth.right_from_left.linear().transpose()).angle() * 180.0 / M_PI;
  EXPECT_LT(translation_error, 0.5);
  EXPECT_LT(rotation_error_deg, 0.05);
  ::testing::Test::RecordProperty("translation_error_mm", std::to_string(translation_error));
  ::testing::Test::RecordProperty("rotation_error_deg", std::to_string(rotation_error_deg));
  EXPECT_LT(result.rms_left_px, 0.1);
  EXPECT_LT(result.rms_right_px, 0.1);
  EXPECT_LT(result.rms_stereo_px, 0.1);
  EXPECT_LT(result.epipolar_rms_px, 0.1);
}

}  // namespace nir::testing
