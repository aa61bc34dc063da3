// FrameProcessor end to end on rendered images (Simulation's StereoSimulator, exact truth): detection
// in both views, recognition, pose. The renderer's truth is independent of every stage under test.
#include "Tracking/frame_processor.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "Simulation/scene.h"
#include "Simulation/stereo_simulator.h"

namespace nir {
namespace {

Scene TwoToolScene(int frames, int loose) {
  nlohmann::json motion = {{"type", "random_facing"}, {"centre", {215, 0, 1500}},
                           {"extent", {300, 260, 600}}, {"max_angle_deg", 45}};
  nlohmann::json scene = {{"rig", "paper"}, {"frames", frames}, {"frame_rate_hz", 10}, {"seed", 5u},
                          {"tools", {{{"definition", "ToolA"}, {"motion", motion}},
                                     {{"definition", "ToolC"}, {"motion", motion}}}}};
  nlohmann::json sphere_motion = {{"type", "random_facing"}, {"centre", {215, 0, 1500}},
                                  {"extent", {400, 350, 600}}};
  for (int s = 0; s < loose; ++s) scene["loose_spheres"].push_back({{"motion", sphere_motion}});
  scene["glints"] = {{{"tool", "ToolA"}, {"start", {0, 120, -10}}, {"end", {2, 150, -11}},
                      {"width_mm", 1.5}, {"brightness", 1.5}}};
  return ParseScene(scene, "", "test scene");
}

bool Detected(const SphereViewTruth& truth, const ViewDetections& detections) {
  if (!truth.visible || !truth.centre_px) return false;
  for (const auto& d : detections.markers)
    if ((d.pixel - *truth.centre_px).norm() < 0.5) return true;
  return false;
}

class RenderedFrames : public ::testing::TestWithParam<std::string> {};

// Every tool the truth calls visible with at least five markers seen is found, and nothing reported
// is wrong: right identity, tip within 1 mm of the truth.
TEST_P(RenderedFrames, FindsVisibleToolsWithAccurateTips) {
  const std::string recognizer = GetParam();
  const Scene scene = TwoToolScene(8, 4);
  StereoSimulator simulator(scene);
  const std::vector<ToolDefinition> tools = {PaperTool('A'), PaperTool('B'), PaperTool('C')};
  FrameProcessorOptions options;
  options.recognizer = recognizer;
  FrameProcessor processor(scene.rig, tools, options);
  int expected = 0, found = 0;
  for (int i = 0; i < scene.frames; ++i) {
    const SimulatedFrame frame = simulator.Render(i);
    const ProcessedFrame processed = processor.Process(frame.frame);
    ASSERT_EQ(processed.tracked.tools.size(), 3u);
    EXPECT_EQ(processed.tracked.frame, frame.frame.name);
    EXPECT_FALSE(processed.tracked.tools[1].visible) << "ToolB is not in the scene";
    EXPECT_GT(processed.timings.detect_left_ms, 0.0);
    EXPECT_GE(processed.timings.total_ms, processed.timings.recognize_ms);
    for (int k = 0; k < 2; ++k) {
      const int t = k == 0 ? 0 : 2;
      const ToolPose& out = processed.tracked.tools[t];
      // Markers the detector found in both views (its misses, e.g. merged blobs, are not
      // recognition's): a detection within 0.5 px of the true centre.
      int seen = 0;
      for (int m = 0; m < 6; ++m) {
        const int sphere = k * 6 + m;  // the scene's spheres: tool markers in order, then loose
        seen += Detected(frame.left[sphere], processed.left) && Detected(frame.right[sphere], processed.right);
      }
      const bool clear = seen >= 5;
      if (recognizer == "paper" ? seen == 6 : clear) ++expected;
      if (!out.visible) continue;
      const Eigen::Vector3d true_tip = frame.state.tracker_from_tool[k] * *tools[t].tip;
      EXPECT_LT((*out.tip - true_tip).norm(), 1.0) << "frame " << i << " tool " << t;
      if (recognizer == "paper" ? seen == 6 : clear) ++found;
    }
  }
  // The paper's recognizer may miss some (it reports 95-96 %); the default must find them all.
  if (recognizer == "default") EXPECT_EQ(found, expected);
  else EXPECT_GE(found, expected * 3 / 4);
  EXPECT_GT(expected, 8);
}

INSTANTIATE_TEST_SUITE_P(Recognizers, RenderedFrames, ::testing::Values("default", "paper"));

TEST(FrameProcessor, RejectsBadConfigurationAndImages) {
  const std::vector<ToolDefinition> tools = {PaperTool('A')};
  FrameProcessorOptions options;
  options.recognizer = "nope";
  EXPECT_THROW(FrameProcessor(PaperRig(), tools, options), std::invalid_argument);
  options = {};
  options.pose.reference_tool = "ToolZ";
  EXPECT_THROW(FrameProcessor(PaperRig(), tools, options), std::invalid_argument);
  EXPECT_THROW(FrameProcessor(PaperRig(), {}, {}), std::invalid_argument);
  FrameProcessor processor(PaperRig(), tools);
  StereoFrame frame;
  frame.left = cv::Mat::zeros(100, 100, CV_8UC1);
  frame.right = cv::Mat::zeros(100, 100, CV_8UC1);
  EXPECT_THROW(processor.Process(frame), std::invalid_argument);
  // Empty detections: every tool listed, none visible.
  const ProcessedFrame empty = processor.ProcessDetections({}, {}, "x", 1.5);
  ASSERT_EQ(empty.tracked.tools.size(), 1u);
  EXPECT_FALSE(empty.tracked.tools[0].visible);
  EXPECT_EQ(empty.tracked.frame, "x");
  EXPECT_DOUBLE_EQ(empty.tracked.timestamp, 1.5);
}

}  // namespace
}  // namespace nir
