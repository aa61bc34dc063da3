// Tracking mode's detection windows against projections made independently of them: every point of
// the ball around every predicted evidence point that projects into an image lands inside one of that
// view's windows (random points, CameraModel::Project through the lens); a prediction too near a camera
// gives none. The evidence points: each tool's markers and its look-alikes' (ToolC holds ToolA's
// four markers and one more, so ToolA's points include that fifth).
#include "Tracking/detection_windows.h"

#include <gtest/gtest.h>

#include <random>

#include "Recognition/tracking_mode.h"

namespace nir {
namespace {

TEST(DetectionWindows, HoldEveryPointOfTheEvidenceBallsThatProjectsIntoTheImage) {
  const StereoRig rig = PaperRig();
  const std::vector<ToolDefinition> tools = {PaperTool('A'), PaperTool('B'), PaperTool('C')};
  const TrackingRecognizer recognizer(rig, tools);
  DetectionWindowOptions options;
  options.evidence_margin_mm = recognizer.evidence_margin_mm();
  const auto& evidence = recognizer.evidence_points();
  ASSERT_EQ(evidence.size(), 3u);
  for (int t = 0; t < 3; ++t) {
    ASSERT_GE(evidence[t].size(), tools[t].markers.size());
    for (std::size_t m = 0; m < tools[t].markers.size(); ++m) EXPECT_EQ(evidence[t][m], tools[t].markers[m]);
  }
  // ToolC's fifth marker, placed on ToolA's four, is among ToolA's points.
  bool fifth = false;
  for (const auto& point : evidence[0]) {
    double nearest = 1e9;
    for (const auto& marker : tools[0].markers) nearest = std::min(nearest, (point - marker).norm());
    fifth = fifth || nearest > 10.0;
  }
  EXPECT_TRUE(fifth) << "ToolA's evidence holds no look-alike marker";
  std::mt19937 random(3);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int inside = 0, checked_poses = 0;
  for (int trial = 0; trial < 40; ++trial) {
    PredictedTool p;
    p.tool = trial % 3;
    p.window_mm = 3.0 + 9.0 * (0.5 + 0.5 * unit(random));
    const Eigen::Vector3d position(215.0 + 250.0 * unit(random), 200.0 * unit(random), 1500.0 + 300.0 * unit(random));
    p.tracker_from_tool = Eigen::Translation3d(position) *
                          Eigen::AngleAxisd(0.6 * unit(random), Eigen::Vector3d(unit(random), unit(random), 1.0).normalized());
    const std::optional<DetectionWindows> windows = PredictedDetectionWindows(rig, evidence, {p}, options);
    ASSERT_TRUE(windows.has_value()) << "trial " << trial;
    ++checked_poses;
    const double radius = p.window_mm + options.evidence_margin_mm + options.sphere_radius_mm;
    for (int view = 0; view < 2; ++view) {
      const CameraModel& camera = view == 0 ? rig.left : rig.right;
      const Eigen::Isometry3d camera_from_tracker = view == 0 ? Eigen::Isometry3d::Identity() : rig.right_from_left;
      const auto& rects = view == 0 ? windows->left : windows->right;
      for (const Eigen::Vector3d& marker : evidence[p.tool])
        for (int k = 0; k < 200; ++k) {
          Eigen::Vector3d offset(unit(random), unit(random), unit(random));
          if (offset.norm() > 1.0) continue;
          if (k % 4 == 0) offset.normalize();  // the ball's surface too
          const std::optional<Eigen::Vector2d> pixel =
              camera.Project(camera_from_tracker * (p.tracker_from_tool * marker + radius * offset));
          if (!pixel) continue;
          bool in_one = false;
          for (const cv::Rect& r : rects)
            in_one = in_one || (pixel->x() >= r.x && pixel->x() < r.x + r.width && pixel->y() >= r.y && pixel->y() < r.y + r.height);
          EXPECT_TRUE(in_one) << "view " << view << " trial " << trial << ": " << pixel->transpose() << " in no window";
          ++inside;
        }
    }
    EXPECT_GT(windows->area_fraction, 0.0);
    EXPECT_LT(windows->area_fraction, 0.1) << "one tool's windows at 1.2-1.8 m cover a tenth of the image";
  }
  EXPECT_EQ(checked_poses, 40);
  EXPECT_GT(inside, 10000);

  PredictedTool near;
  near.tool = 0;
  near.tracker_from_tool = Eigen::Translation3d(0.0, 0.0, 60.0) * Eigen::Isometry3d::Identity();
  EXPECT_FALSE(PredictedDetectionWindows(rig, evidence, {near}, options).has_value()) << "a ball reaching behind the camera";
  near.tool = 7;
  EXPECT_FALSE(PredictedDetectionWindows(rig, evidence, {near}, options).has_value()) << "an unknown tool";
}

}  // namespace
}  // namespace nir
