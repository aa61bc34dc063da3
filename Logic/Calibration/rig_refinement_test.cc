// Refinement of the right camera's pose on synthetic detections (Testing/synthetic_detections.h):
// centres projected through the true rig, whose right camera the bump moved (Simulation/rig_motion.h),
// recognized with the rig file as it was (Tracking/frame_processor.h). Truth: the moved camera.
#include "Calibration/rig_refinement.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>

#include <cmath>
#include <cstdio>
#include <random>

#include "Calibration/stereo_calibration.h"
#include "Simulation/checkerboard_sequence.h"
#include "Simulation/rig_motion.h"
#include "Testing/calibration_test_support.h"
#include "Testing/synthetic_detections.h"
#include "Tracking/frame_processor.h"

namespace nir {
namespace {

struct RefinementCase {
  StereoRig file_rig = PaperRig();
  StereoRig true_rig = PaperRig();
  std::vector<ToolDefinition> tools = {PaperTool('A'), PaperTool('B')};
  std::vector<RefinementFrame> window;
};

StereoRig MovedRig(const RightCameraMove& move) { return nir::MovedRig(PaperRig(), move); }

// The detector undistorts a centre with the rig file's camera, not with the true one: the same
// unless the intrinsics changed.
void NormalizeWithRigFile(const StereoRig& file_rig, SyntheticFrame* frame) {
  for (auto* view : {&frame->left, &frame->right}) {
    const CameraModel& camera = view == &frame->left ? file_rig.left : file_rig.right;
    for (MarkerObservation& m : view->markers)
      if (const auto normalized = camera.PixelToNormalized(m.pixel)) m.normalized = *normalized;
  }
}

// `frames` frames of the tools at random poses at near_mm to far_mm (or all near `fixed_position`
// when given), seen
// through `true_rig`, recognized with the paper's rig file.
RefinementCase MakeWindow(const StereoRig& true_rig, int frames, std::uint32_t seed, double noise_px = 0.05,
                          std::vector<ToolDefinition> tools = {PaperTool('A'), PaperTool('B')},
                          const Eigen::Vector3d* fixed_position = nullptr, double near_mm = 1200, double far_mm = 1800) {
  RefinementCase c;
  c.true_rig = true_rig;
  c.tools = tools;
  FrameProcessor processor(c.file_rig, c.tools);
  std::mt19937 rng(seed);
  SyntheticOptions options;
  options.noise_px = noise_px;
  for (int i = 0; i < frames; ++i) {
    SyntheticScene scene;
    for (const ToolDefinition& tool : c.tools) {
      Eigen::Isometry3d pose = RandomFacingPose(true_rig, tool, near_mm, far_mm, 35, rng);
      if (fixed_position) pose.translation() = *fixed_position + Eigen::Vector3d(0, 120.0 * (&tool - &c.tools[0]), 0);
      scene.tracker_from_tool.push_back(pose);
    }
    SyntheticFrame synthetic = MakeSyntheticFrame(true_rig, c.tools, scene, options, rng);
    NormalizeWithRigFile(c.file_rig, &synthetic);
    const ProcessedFrame processed = processor.ProcessDetections(synthetic.left, synthetic.right);
    RefinementFrame frame = CollectSightings(c.tools, processed.matches, processed.left, processed.right);
    frame.name = std::to_string(i);
    c.window.push_back(std::move(frame));
  }
  return c;
}

std::string RefinedLabel(const RigRefinementResult& r) {
  char text[160];
  std::snprintf(text, sizeof text, "refined from 60 frames (held-out %.3f -> %.3f px)", r.held_out_rms_before_px,
                r.held_out_rms_after_px);
  return text;
}

// Mahalanobis distance of the refinement's update from the true one.
double SigmasFromTruth(const RigRefinementResult& r, const RefinementCase& c) {
  const Vector6d truth = RightCameraUpdate(c.file_rig.right_from_left, c.true_rig.right_from_left);
  const Vector6d error = r.update - truth;
  return std::sqrt(error.dot(r.covariance.ldlt().solve(error)));
}

TEST(RigRefinement, ABumpedRigIsRefinedToWithinItsCovarianceOfTheTruth) {
  struct Case {
    const char* what;
    RightCameraMove move;
  };
  std::vector<Case> cases = {{"0.05 deg about the vertical axis", {}}, {"0.1 deg about the vertical axis", {}},
                             {"0.3 mm sideways", {}}};
  cases[0].move.rotation_deg = {0, 0.05, 0};
  cases[1].move.rotation_deg = {0, 0.1, 0};
  cases[2].move.translation_mm = {0.3, 0, 0};
  int seed = 1;
  for (const Case& k : cases) {
    const RefinementCase c = MakeWindow(MovedRig(k.move), 60, seed++);
    const RigRefinementResult r = RefineRig(c.file_rig, c.tools, c.window);
    std::printf("%s: %s (%.2f sigma from the truth, point sigma %.3f mm, %.3f s)\n", k.what, r.reason.c_str(),
                SigmasFromTruth(r, c), r.point_sigma_mm, r.seconds);
    ASSERT_TRUE(r.accepted) << k.what << ": " << r.reason;
    // chi-square with 6 degrees of freedom: exceeded with probability 1e-3 at 22.46 (4.7 sigma).
    EXPECT_LT(SigmasFromTruth(r, c), 4.7) << k.what;
    const Vector6d error = r.update - RightCameraUpdate(c.file_rig.right_from_left, c.true_rig.right_from_left);
    for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(error(i)), 3.5 * std::sqrt(r.covariance(i, i))) << k.what << " " << i;
    EXPECT_LT(r.held_out_rms_after_px, r.held_out_rms_before_px) << k.what;
    EXPECT_LT(r.fit_rms_after_px, 0.1) << k.what;  // the noise is 0.05 px per coordinate
    EXPECT_TRUE(r.rig.right_from_left.isApprox(r.proposed_right_from_left));
    // The covariance is a real one: positive definite, and small (a turn to a few thousandths of a degree).
    EXPECT_GT(r.covariance.ldlt().vectorD().minCoeff(), 0.0);
    EXPECT_LT(std::sqrt(r.covariance(1, 1)) * 180 / M_PI, 0.01) << k.what;
  }
}

TEST(RigRefinement, AnUnbumpedRigDoesNotMoveBeyondItsCovariance) {
  for (std::uint32_t seed : {21u, 22u, 23u}) {
    const RefinementCase c = MakeWindow(PaperRig(), 60, seed);
    const RigRefinementResult r = RefineRig(c.file_rig, c.tools, c.window);
    std::printf("unbumped, seed %u: %s\n", seed, r.reason.c_str());
    ASSERT_TRUE(r.solved) << r.reason;
    EXPECT_LT(SigmasFromTruth(r, c), 4.7);
    if (!r.accepted) {
      EXPECT_NE(r.reason.find("held-out"), std::string::npos) << r.reason;
      EXPECT_TRUE(r.rig.right_from_left.isApprox(c.file_rig.right_from_left));
    }
  }
}

TEST(RigRefinement, AWindowWithTooLittleIsRefusedWithTheReason) {
  RightCameraMove yaw;
  yaw.rotation_deg = {0, 0.1, 0};
  const StereoRig bumped = MovedRig(yaw);
  {
    const RefinementCase c = MakeWindow(bumped, 10, 3);
    const RigRefinementResult r = RefineRig(c.file_rig, c.tools, c.window);
    EXPECT_FALSE(r.accepted);
    EXPECT_FALSE(r.solved);
    EXPECT_NE(r.reason.find("too few frames"), std::string::npos) << r.reason;
    EXPECT_TRUE(r.rig.right_from_left.isApprox(c.file_rig.right_from_left));
  }
  {
    // One tool of six markers: 25 frames give at most 150 markers.
    const RefinementCase c = MakeWindow(bumped, 25, 4, 0.05, {PaperTool('A')});
    const RigRefinementResult r = RefineRig(c.file_rig, c.tools, c.window);
    EXPECT_FALSE(r.accepted);
    EXPECT_NE(r.reason.find("too few markers"), std::string::npos) << r.reason;
  }
  {
    // Turned every way but held at one place.
    const Eigen::Vector3d place(100, -50, 1500);
    const RefinementCase c = MakeWindow(bumped, 60, 5, 0.05, {PaperTool('A'), PaperTool('B')}, &place);
    const RigRefinementResult r = RefineRig(c.file_rig, c.tools, c.window);
    EXPECT_FALSE(r.accepted);
    EXPECT_NE(r.reason.find("spread"), std::string::npos) << r.reason;
    EXPECT_LT(r.spread_mm, 30.0);
  }
  {
    // Centres ten times noisier (and saying so), few frames: the update is too uncertain to apply.
    const RefinementCase c = MakeWindow(bumped, 27, 6, 0.5);
    const RigRefinementResult r = RefineRig(c.file_rig, c.tools, c.window);
    std::printf("noisy: %s (point sigma %.3f mm)\n", r.reason.c_str(), r.point_sigma_mm);
    EXPECT_FALSE(r.accepted);
    EXPECT_NE(r.reason.find("weakly constrained"), std::string::npos) << r.reason;
    EXPECT_GT(r.point_sigma_mm, 0.1);
  }
}

// The extrinsics alone from board views, the rig file's intrinsics kept (as the refinement keeps them):
// the corners undistorted through the file's camera models, then cv::stereoCalibrate on normalized
// coordinates (K = I, no distortion) with CALIB_FIX_INTRINSIC.
Eigen::Isometry3d BoardExtrinsics(const StereoRig& file_rig, const std::vector<StereoBoardView>& views,
                                  const CalibrationTarget& target) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> left, right;
  for (const StereoBoardView& view : views) {
    std::vector<cv::Point2f> l, r;
    for (std::size_t k = 0; k < view.left.size(); ++k) {
      const auto nl = file_rig.left.PixelToNormalized({view.left[k].x, view.left[k].y});
      const auto nr = file_rig.right.PixelToNormalized({view.right[k].x, view.right[k].y});
      if (!nl || !nr) break;
      l.emplace_back(static_cast<float>(nl->x()), static_cast<float>(nl->y()));
      r.emplace_back(static_cast<float>(nr->x()), static_cast<float>(nr->y()));
    }
    if (l.size() != view.left.size()) continue;
    object.push_back(target.ObjectPoints());
    left.push_back(l);
    right.push_back(r);
  }
  cv::Mat k1 = cv::Mat::eye(3, 3, CV_64F), k2 = cv::Mat::eye(3, 3, CV_64F), d1, d2, rotation, translation, e, f;
  cv::stereoCalibrate(object, left, right, k1, d1, k2, d2, cv::Size(1, 1), rotation, translation, e, f,
                      cv::CALIB_FIX_INTRINSIC);
  Eigen::Isometry3d right_from_left = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) right_from_left.linear()(i, j) = rotation.at<double>(i, j);
    right_from_left.translation()(i) = translation.at<double>(i);
  }
  return right_from_left;
}

struct TipFigures {
  int valid = 0, poses = 0;
  double rms_mm = 0.0, max_mm = 0.0;
};

// Tips of `frames` frames of the tools at random poses, seen through `true_rig`, tracked with
// `used_rig`, against the true tips.
TipFigures TipErrors(const StereoRig& true_rig, const StereoRig& used_rig, const std::vector<ToolDefinition>& tools,
                     int frames, std::uint32_t seed, double noise_px) {
  FrameProcessor processor(used_rig, tools);
  std::mt19937 rng(seed);
  SyntheticOptions options;
  options.noise_px = noise_px;
  TipFigures figures;
  double sum = 0.0;
  for (int i = 0; i < frames; ++i) {
    SyntheticScene scene;
    for (const ToolDefinition& tool : tools) scene.tracker_from_tool.push_back(RandomFacingPose(true_rig, tool, 1200, 1800, 35, rng));
    SyntheticFrame synthetic = MakeSyntheticFrame(true_rig, tools, scene, options, rng);
    NormalizeWithRigFile(used_rig, &synthetic);
    const ProcessedFrame processed = processor.ProcessDetections(synthetic.left, synthetic.right);
    for (std::size_t t = 0; t < tools.size(); ++t) {
      ++figures.poses;
      const ToolPose& pose = processed.tracked.tools[t];
      if (!pose.visible || !pose.tip) continue;
      const double error = (*pose.tip - *scene.tracker_from_tool[t] * *tools[t].tip).norm();
      ++figures.valid;
      sum += error * error;
      figures.max_mm = std::max(figures.max_mm, error);
    }
  }
  figures.rms_mm = figures.valid ? std::sqrt(sum / figures.valid) : 0.0;
  return figures;
}

// The figures of docs/results/rig-health.md, "Refinement": tip errors before the bump, after it with
// the old rig file, with the refined rig, and with a fresh checkerboard calibration of the moved rig
// (20 views of a 9x6 board, corners with 0.02 px noise, Calibration/stereo_calibration.h).
TEST(RigRefinementFigures, TipErrorsBeforeAndAfterTheBumpRefinedAndFreshlyCalibrated) {
  struct Case {
    const char* what;
    RightCameraMove move;
  };
  std::vector<Case> cases = {{"0.05 deg about y, 0.2 mm along x", {}}, {"0.1 deg about y", {}},
                             {"0.1 deg about z (optical)", {}}, {"0.3 mm along x", {}}};
  cases[0].move.rotation_deg = {0, 0.05, 0};
  cases[0].move.translation_mm = {0.2, 0, 0};
  cases[1].move.rotation_deg = {0, 0.1, 0};
  cases[2].move.rotation_deg = {0, 0, 0.1};
  cases[3].move.translation_mm = {0.3, 0, 0};
  const std::vector<ToolDefinition> tools = {PaperTool('A'), PaperTool('B')};
  const int frames = 300;
  const double kNoise = 0.02;
  const int kBoardViews = 20;          // the default of `nirtrack simulate-board`
  const double kCornerNoise = 0.02;  // px per centre coordinate, as the rendered sequences' centres
  const TipFigures before = TipErrors(PaperRig(), PaperRig(), tools, frames, 100, kNoise);
  std::printf("| bump of the right camera | rig | valid tips | tip RMS | worst tip |\n|---|---|---|---|---|\n");
  const auto row = [&](const char* what, const char* rig, const TipFigures& f) {
    std::printf("| %s | %s | %d of %d | %.3f mm | %.3f mm |\n", what, rig, f.valid, f.poses, f.rms_mm, f.max_mm);
  };
  row("none", "the rig file", before);
  double seconds = 0.0;
  std::uint32_t seed = 200;
  for (const Case& k : cases) {
    const StereoRig moved = MovedRig(k.move);
    const RefinementCase c = MakeWindow(moved, 60, seed++, kNoise);
    const RigRefinementResult r = RefineRig(c.file_rig, c.tools, c.window);
    ASSERT_TRUE(r.accepted) << k.what << ": " << r.reason;
    seconds += r.seconds;
    BoardSequenceOptions board;
    board.board = Checkerboard{9, 6, 50.0, 50.0};
    board.views = kBoardViews;
    board.seed = seed;
    const std::vector<StereoBoardView> views = testing::ProjectedBoardViews(moved, board, kCornerNoise, seed, false);
    const CalibrationTarget target = ParseCalibrationTarget("checkerboard:9x6:50");
    const StereoCalibrationResult fresh = CalibrateStereo(views, target, cv::Size(moved.left.width(), moved.left.height()));
    StereoRig fresh_extrinsics = PaperRig();
    fresh_extrinsics.right_from_left = BoardExtrinsics(PaperRig(), views, target);
    const TipFigures unrefined = TipErrors(moved, PaperRig(), tools, frames, 100, kNoise);
    const TipFigures refined = TipErrors(moved, r.rig, tools, frames, 100, kNoise);
    const TipFigures calibrated = TipErrors(moved, fresh.rig, tools, frames, 100, kNoise);
    const TipFigures board_extrinsics = TipErrors(moved, fresh_extrinsics, tools, frames, 100, kNoise);
    row(k.what, "the old rig file", unrefined);
    row(k.what, RefinedLabel(r).c_str(), refined);
    char label[160];
    std::snprintf(label, sizeof label, "fresh checkerboard calibration (R off by %.4f deg, T by %.3f mm)",
                  Eigen::AngleAxisd(fresh.rig.right_from_left.linear() * moved.right_from_left.linear().transpose()).angle() * 180 / M_PI,
                  (fresh.rig.right_from_left.translation() - moved.right_from_left.translation()).norm());
    row(k.what, label, calibrated);
    std::snprintf(label, sizeof label, "fresh board calibration of the extrinsics, intrinsics kept (R off by %.4f deg, T by %.3f mm)",
                  Eigen::AngleAxisd(fresh_extrinsics.right_from_left.linear() * moved.right_from_left.linear().transpose()).angle() * 180 / M_PI,
                  (fresh_extrinsics.right_from_left.translation() - moved.right_from_left.translation()).norm());
    row(k.what, label, board_extrinsics);
    EXPECT_GT(refined.valid, before.valid * 9 / 10) << k.what;
    // Against the board calibration that, like the refinement, keeps the intrinsics: the full one
    // (OpenCV's model, without the paper rig's skew) is off by hundredths of a degree, and tracks nothing.
    ASSERT_GT(board_extrinsics.valid, before.valid * 9 / 10) << k.what;
    EXPECT_LT(refined.rms_mm, 1.2 * board_extrinsics.rms_mm) << k.what;
    EXPECT_LT(refined.rms_mm, 1.2 * before.rms_mm) << k.what;
  }
  std::printf("refinement: %.3f s per window of 60 frames (two tools, six markers each)\n", seconds / cases.size());
}

TEST(RigRefinementFocal, ARightFocalLengthThatChangedIsRefinedToWithinItsCovariance) {
  const std::vector<ToolDefinition> tools = {PaperTool('A'), PaperTool('B')};
  const double kNoise = 0.02;
  for (const double change : {1e-3, -2e-3}) {
    // A lens that warmed up, or was refocused.
    const StereoRig moved = WithRightFocalChange(PaperRig(), change);
    const RefinementCase c = MakeWindow(moved, 60, 300, kNoise);
    RigRefinementOptions with_focal;
    with_focal.refine_focal = true;
    const RigRefinementResult pose_only = RefineRig(c.file_rig, c.tools, c.window);
    const RigRefinementResult r = RefineRig(c.file_rig, c.tools, c.window, with_focal);
    const TipFigures before = TipErrors(PaperRig(), PaperRig(), tools, 300, 100, kNoise);
    const TipFigures unrefined = TipErrors(moved, PaperRig(), tools, 300, 100, kNoise);
    const TipFigures refined_pose = TipErrors(moved, pose_only.rig, tools, 300, 100, kNoise);
    const TipFigures refined = TipErrors(moved, r.rig, tools, 300, 100, kNoise);
    std::printf("right focal %+.0f ppm: %s (variance inflation %.1f, point sigma %.3f mm, depth spread %.1f mm)\n  pose only: %s\n",
                change * 1e6, r.reason.c_str(), r.focal.variance_inflation, r.point_sigma_mm, r.depth_spread_mm, pose_only.reason.c_str());
    std::printf("  tips (valid of 600, RMS, worst): unbumped %d %.3f %.3f; old rig %d %.3f %.3f; pose refined %d %.3f %.3f; "
                "pose and focal refined %d %.3f %.3f mm\n", before.valid, before.rms_mm, before.max_mm, unrefined.valid,
                unrefined.rms_mm, unrefined.max_mm, refined_pose.valid, refined_pose.rms_mm, refined_pose.max_mm, refined.valid,
                refined.rms_mm, refined.max_mm);
    ASSERT_TRUE(r.accepted) << r.reason;
    ASSERT_TRUE(r.focal.refined) << r.focal.note;
    EXPECT_LT(std::abs(r.focal.change - change), 3.5 * r.focal.sigma);
    EXPECT_LT(r.focal.sigma, 0.25 * std::abs(change));  // determined, not a guess
    EXPECT_NEAR(r.rig.right.fx(), PaperRig().right.fx() * (1.0 + r.focal.change), 1e-9);
    EXPECT_EQ(r.rig.left.camera_matrix(), PaperRig().left.camera_matrix());
    EXPECT_EQ(r.rig.right.camera_matrix()(0, 2), PaperRig().right.camera_matrix()(0, 2));
    // The held-out frames say the focal length explains what the pose alone cannot.
    EXPECT_LT(r.held_out_rms_after_px, pose_only.held_out_rms_after_px);
    EXPECT_GT(refined.valid, before.valid * 9 / 10);
    EXPECT_LT(refined.rms_mm, 1.2 * before.rms_mm);
    EXPECT_LT(refined.rms_mm, refined_pose.rms_mm);
  }
}

TEST(RigRefinementFocal, FocalLengthsTheWindowDoesNotDetermineAreKeptAndThePoseAloneRefined) {
  // The tools across the view, turned every way, but at one depth.
  RightCameraMove yaw;
  yaw.rotation_deg = {0, 0.1, 0};
  RefinementCase c = MakeWindow(MovedRig(yaw), 60, 7, 0.05, {PaperTool('A'), PaperTool('B')}, nullptr, 1500, 1500);
  RigRefinementOptions options;
  options.refine_focal = true;
  const RigRefinementResult r = RefineRig(c.file_rig, c.tools, c.window, options);
  std::printf("one depth: %s (focal point sigma %.3f mm, focal sigma %.0f ppm, variance inflation %.1f, depth spread %.1f mm)\n",
              r.reason.c_str(), r.focal.point_sigma_mm, r.focal.sigma * 1e6, r.focal.variance_inflation, r.depth_spread_mm);
  EXPECT_TRUE(r.focal.solved);
  EXPECT_FALSE(r.focal.refined);
  EXPECT_LT(r.depth_spread_mm, options.min_spread_mm);
  EXPECT_NE(r.focal.note.find("focal length kept: too little spread of the tool depths"), std::string::npos) << r.focal.note;
  // What the spread rules guard against: the tools turned every way at one place (both spreads below
  // the minimum, the rules relaxed to see the fit) leave the focal length many times less determined
  // than tools at 1.2 to 1.8 m do, while the uncertainty at the window's own positions stays small.
  const Eigen::Vector3d place(0, -60, 1500);
  const RefinementCase one_place = MakeWindow(MovedRig(yaw), 60, 7, 0.05, {PaperTool('A'), PaperTool('B')}, &place);
  const RefinementCase spread = MakeWindow(MovedRig(yaw), 60, 7, 0.05);
  RigRefinementOptions relaxed = options;
  relaxed.min_spread_mm = 0.0;
  const RigRefinementResult p = RefineRig(one_place.file_rig, one_place.tools, one_place.window, relaxed);
  const RigRefinementResult s = RefineRig(spread.file_rig, spread.tools, spread.window, options);
  std::printf("one place: focal sigma %.0f ppm, variance inflation %.1f, point sigma %.3f mm; 1.2 to 1.8 m: %.0f ppm, %.1f, "
              "%.3f mm\n", p.focal.sigma * 1e6, p.focal.variance_inflation, p.focal.point_sigma_mm,
              s.focal.sigma * 1e6, s.focal.variance_inflation, s.focal.point_sigma_mm);
  EXPECT_TRUE(s.focal.refined) << s.focal.note;
  EXPECT_GT(p.focal.sigma, 10.0 * s.focal.sigma);
  EXPECT_LT(p.focal.point_sigma_mm, options.max_point_sigma_mm);
  // The rig's cameras are the file's whatever else is decided.
  EXPECT_EQ(r.rig.left.camera_matrix(), c.file_rig.left.camera_matrix());
  EXPECT_EQ(r.rig.right.camera_matrix(), c.file_rig.right.camera_matrix());
}

TEST(RigRefinement, ASightingOfAnUnknownToolOrMarkerIsAnError) {
  std::vector<RefinementFrame> window(1);
  window[0].name = "f0";
  ToolSighting s;
  s.tool = 3;
  window[0].sightings.push_back(s);
  EXPECT_THROW(RefineRig(PaperRig(), {PaperTool('A')}, window), std::invalid_argument);
  window[0].sightings[0].tool = 0;
  window[0].sightings[0].markers = {0, 1, 7};
  window[0].sightings[0].left = window[0].sightings[0].right = std::vector<Eigen::Vector2d>(3, Eigen::Vector2d::Zero());
  window[0].sightings[0].left_sigma_px = window[0].sightings[0].right_sigma_px = {0.1, 0.1, 0.1};
  EXPECT_THROW(RefineRig(PaperRig(), {PaperTool('A')}, window), std::invalid_argument);
  window[0].sightings[0].markers = {0, 1, 2};
  window[0].sightings[0].left[1].x() = std::nan("");
  EXPECT_THROW(RefineRig(PaperRig(), {PaperTool('A')}, window), std::invalid_argument);
  window[0].sightings[0].left[1].x() = 0.0;
  EXPECT_NO_THROW(RefineRig(PaperRig(), {PaperTool('A')}, window));  // refused (too few frames), not an error
}

}  // namespace
}  // namespace nir
