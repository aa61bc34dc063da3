#include "Simulation/stereo_simulator.h"

#include <gtest/gtest.h>


#include "Simulation/simulated_source.h"
#include "Testing/blob_centroid.h"

namespace nir {
namespace {

using nlohmann::json;

TEST(StereoSimulator, TruthMatchesRigToolsAndImages) {
  StereoSimulator simulator(DefaultScene());
  const Scene& scene = simulator.scene();
  int checked = 0;
  for (int index : {0, 40, 120}) {
    const SimulatedFrame frame = simulator.Render(index);
    EXPECT_EQ(frame.truth.frame, StereoSimulator::FrameName(index));
    EXPECT_DOUBLE_EQ(frame.truth.timestamp, index / scene.frame_rate_hz);
    ASSERT_EQ(frame.truth.tools.size(), scene.tools.size());
    for (std::size_t t = 0; t < scene.tools.size(); ++t) {
      const ToolPose& pose = frame.truth.tools[t];
      const ToolDefinition& tool = scene.tools[t].definition;
      EXPECT_EQ(pose.name, tool.name);
      ASSERT_EQ(pose.markers.size(), tool.markers.size());
      ASSERT_TRUE(pose.visible) << tool.name << " frame " << index;  // the default scene keeps both in view
      ASSERT_TRUE(pose.tip.has_value());
      EXPECT_LT((*pose.tip - pose.tracker_from_tool * *tool.tip).norm(), 1e-9);
      for (std::size_t m = 0; m < tool.markers.size(); ++m) {
        if (!pose.markers[m]) continue;
        const Eigen::Vector3d marker = *pose.markers[m];
        EXPECT_LT((marker - pose.tracker_from_tool * tool.markers[m]).norm(), 1e-9);
        // Independently: project with the rig and find the blob in each image at that place.
        const auto left_px = scene.rig.left.Project(marker);
        const auto right_px = scene.rig.right.Project(scene.rig.right_from_left * marker);
        ASSERT_TRUE(left_px && right_px);
        EXPECT_LT((testing::WindowCentroid(frame.frame.left, *left_px, 7, 6.0) - *left_px).norm(), 0.3);
        EXPECT_LT((testing::WindowCentroid(frame.frame.right, *right_px, 7, 6.0) - *right_px).norm(), 0.3);
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 24);
}

TEST(StereoSimulator, ToolTurnedAwayIsNotVisible) {
  const Scene scene = ParseScene(json::parse(R"({"tools": [
      {"definition": "ToolA", "motion": {"type": "static", "position": [215, 0, 1500],
       "rotation": [[1,0,0],[0,1,0],[0,0,1]]}},
      {"definition": "ToolB", "motion": {"type": "static", "position": [215, 0, 1500],
       "rotation": [[1,0,0],[0,-1,0],[0,0,-1]]}}]})"),
                                 "", "test");
  StereoSimulator simulator(scene);
  const SimulatedFrame frame = simulator.Render(0);
  // ToolA's markers face +z, away from the cameras; ToolB is turned over and faces them.
  EXPECT_FALSE(frame.truth.tools[0].visible);
  for (const auto& marker : frame.truth.tools[0].markers) EXPECT_FALSE(marker.has_value());
  EXPECT_TRUE(frame.truth.tools[1].visible);
}

TEST(StereoSimulator, PartlyHiddenToolReportsOnlyMarkersSeenInBothViews) {
  // Far to the left: inside the left camera's view, outside the right one's.
  const Scene scene = ParseScene(json::parse(R"({"tools": [{"definition": "ToolC",
      "motion": {"type": "static", "position": [-420, 0, 1300]}}],
      "loose_spheres": [{"position": [215, 0, 1500]}, {"position": [-450, 100, 1300]}]})"),
                                 "", "test");
  StereoSimulator simulator(scene);
  const SimulatedFrame frame = simulator.Render(0);
  int left_visible = 0;
  for (std::size_t s = 0; s < 6; ++s) left_visible += frame.left[s].visible;
  EXPECT_GT(left_visible, 0);
  EXPECT_FALSE(frame.truth.tools[0].visible);
  ASSERT_EQ(frame.truth.stray_markers.size(), 1u);  // only the loose sphere seen by both
  EXPECT_LT((frame.truth.stray_markers[0] - Eigen::Vector3d(215, 0, 1500)).norm(), 1e-9);
}

TEST(StereoSimulator, SameSeedSameFramesOtherSeedOtherFrames) {
  json scene_json = json::parse(DefaultSceneJson());
  StereoSimulator a(ParseScene(scene_json, "", "a")), b(ParseScene(scene_json, "", "b"));
  scene_json["seed"] = 2;
  StereoSimulator c(ParseScene(scene_json, "", "c"));
  const SimulatedFrame fa = a.Render(17);
  b.Render(3);  // rendering order does not matter
  const SimulatedFrame fb = b.Render(17);
  const SimulatedFrame fc = c.Render(17);
  EXPECT_EQ(cv::norm(fa.frame.left, fb.frame.left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(fa.frame.right, fb.frame.right, cv::NORM_INF), 0.0);
  EXPECT_EQ(fa.truth.tools[0].tracker_from_tool.matrix(), fb.truth.tools[0].tracker_from_tool.matrix());
  EXPECT_GT(cv::norm(fa.frame.left, fc.frame.left, cv::NORM_L1), 0.0);
  EXPECT_NE(fa.truth.tools[0].tracker_from_tool.matrix(), fc.truth.tools[0].tracker_from_tool.matrix());
}

TEST(SimulatedSource, DeliversTheScenesFramesWithTruth) {
  json scene_json = json::parse(DefaultSceneJson());
  scene_json["frames"] = 3;
  SimulatedSource source(ParseScene(scene_json, "", "three"), {0.0, -1});
  EXPECT_FALSE(source.last_truth().has_value());
  int count = 0;
  while (auto frame = source.Next()) {
    EXPECT_EQ(frame->index, count);
    EXPECT_EQ(frame->left.size(), cv::Size(1280, 1024));
    ASSERT_TRUE(source.last_truth().has_value());
    EXPECT_EQ(source.last_truth()->frame, frame->name);
    ++count;
  }
  EXPECT_EQ(count, 3);
  EXPECT_NE(source.Describe().find("unpaced"), std::string::npos);
}

}  // namespace
}  // namespace nir
