// FrameProcessor end to end on rendered images (Simulation's StereoSimulator, exact truth): detection
// in both views, recognition, pose. The renderer's truth is independent of every stage under test.
#include "Tracking/frame_processor.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdio>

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

// Tracking mode detecting only its windows, against tracking mode detecting the whole image and
// against the full search every frame, on rendered frames of ToolA and ToolC moving smoothly (100 Hz)
// among loose spheres, with ToolB (ToolA's other side) configured too. Windows are detected on most
// frames and cover a small share of the pixels; the tools reported are those the whole image gives,
// at the same poses; nothing reported is wrong (identity, tip within 1 mm of the truth).
Scene SmoothScene(int frames, nlohmann::json tool_c_motion) {
  nlohmann::json smooth = {{"type", "smooth_random"}, {"centre", {215, 0, 1500}}, {"extent", {260, 220, 400}},
                           {"max_angle_deg", 35}, {"period_s", 3}};
  nlohmann::json loose = {{"type", "random_facing"}, {"centre", {215, 0, 1500}}, {"extent", {400, 350, 600}}};
  nlohmann::json scene = {{"rig", "paper"}, {"frames", frames}, {"frame_rate_hz", 100}, {"seed", 11u},
                          {"tools", {{{"definition", "ToolA"}, {"motion", smooth}},
                                     {{"definition", "ToolC"}, {"motion", tool_c_motion.is_null() ? smooth : tool_c_motion}}}}};
  for (int s = 0; s < 4; ++s) scene["loose_spheres"].push_back({{"motion", loose}});
  return ParseScene(scene, "", "test scene");
}

FrameProcessorOptions TrackingOptions(bool windowed) {
  FrameProcessorOptions options;
  options.full_search_every = 20;
  options.windowed_detection = windowed;
  return options;
}

TEST(FrameProcessor, TrackingWindowsReportWhatTheWholeImageGives) {
  const Scene scene = SmoothScene(240, nullptr);
  StereoSimulator simulator(scene);
  const std::vector<ToolDefinition> tools = {PaperTool('A'), PaperTool('B'), PaperTool('C')};
  FrameProcessor windowed(scene.rig, tools, TrackingOptions(true));
  FrameProcessor whole(scene.rig, tools, TrackingOptions(false));
  FrameProcessor full(scene.rig, tools, {});
  int windowed_frames = 0, differing = 0, reported = 0, full_reported = 0;
  double fraction_sum = 0.0;
  for (int i = 0; i < scene.frames; ++i) {
    const SimulatedFrame frame = simulator.Render(i);
    const ProcessedFrame w = windowed.Process(frame.frame);
    const ProcessedFrame a = whole.Process(frame.frame);
    const ProcessedFrame f = full.Process(frame.frame);
    EXPECT_TRUE(a.whole_image_detected && f.whole_image_detected);
    if (!w.whole_image_detected) {
      ++windowed_frames;
      fraction_sum += w.detected_fraction;
      EXPECT_LE(w.left.markers.size(), a.left.markers.size()) << "frame " << i;
    }
    EXPECT_FALSE(w.tracked.tools[1].visible) << "frame " << i << ": ToolB is not in the scene";
    for (int t : {0, 2}) {
      const ToolPose& out = w.tracked.tools[t];
      full_reported += f.tracked.tools[t].visible;
      if (out.visible != a.tracked.tools[t].visible) {
        ++differing;
      } else if (out.visible) {
        EXPECT_LT((*out.tip - *a.tracked.tools[t].tip).norm(), 1e-6) << "frame " << i << " tool " << t;
      }
      if (!out.visible) continue;
      ++reported;
      const Eigen::Vector3d true_tip = frame.state.tracker_from_tool[t == 0 ? 0 : 1] * *tools[t].tip;
      EXPECT_LT((*out.tip - true_tip).norm(), 1.0) << "frame " << i << " tool " << t;
    }
  }
  std::printf("windows on %d of %d frames, %.1f %% of the pixels; %d tool reports differ from the whole image's; "
              "reported %d (full search every frame %d)\n",
              windowed_frames, scene.frames, 100.0 * fraction_sum / std::max(windowed_frames, 1), differing, reported,
              full_reported);
  EXPECT_GT(windowed_frames, scene.frames * 3 / 4);
  EXPECT_LT(fraction_sum / std::max(windowed_frames, 1), 0.5);
  EXPECT_LE(differing, 2);
  EXPECT_GE(reported, full_reported - 4);
  EXPECT_GT(full_reported, scene.frames);
}

// ToolC enters the view (1 m/s from beyond the left image's edge) while ToolA is tracked in windows:
// it is reported within the full-search period of the first frame the full search reports it, and
// never before the full search sees it.
TEST(FrameProcessor, AToolEnteringIsFoundWithinTheFullSearchPeriod) {
  const nlohmann::json entering = {{"type", "keyframes"}, {"keyframes", {
      {{"time_s", 0.0}, {"position", {-900, 0, 1500}}}, {{"time_s", 1.2}, {"position", {300, 0, 1500}}}}}};
  const Scene scene = SmoothScene(120, entering);
  StereoSimulator simulator(scene);
  const std::vector<ToolDefinition> tools = {PaperTool('A'), PaperTool('B'), PaperTool('C')};
  FrameProcessor windowed(scene.rig, tools, TrackingOptions(true));
  FrameProcessor full(scene.rig, tools, {});
  int first_full = -1, first_windowed = -1, windowed_frames = 0;
  for (int i = 0; i < scene.frames; ++i) {
    const SimulatedFrame frame = simulator.Render(i);
    const ProcessedFrame w = windowed.Process(frame.frame);
    const ProcessedFrame f = full.Process(frame.frame);
    windowed_frames += !w.whole_image_detected;
    if (first_full < 0 && f.tracked.tools[2].visible) first_full = i;
    if (first_windowed < 0 && w.tracked.tools[2].visible) first_windowed = i;
    if (w.tracked.tools[2].visible) {
      EXPECT_GE(first_full, 0) << "frame " << i << ": reported before the full search sees it";
      EXPECT_LT((*w.tracked.tools[2].tip - frame.state.tracker_from_tool[1] * *tools[2].tip).norm(), 1.0);
    }
  }
  std::printf("ToolC first reported: full search frame %d, tracking windows frame %d\n", first_full, first_windowed);
  ASSERT_GT(first_full, 5) << "ToolC must start outside the view";
  ASSERT_GE(first_windowed, first_full);
  EXPECT_LT(first_windowed - first_full, TrackingOptions(true).full_search_every);
  EXPECT_GT(windowed_frames, 40) << "ToolA was hardly tracked in windows";
}

// ToolA held still in windows, then moved 300 mm between two frames (far beyond its windows) and held
// again, ToolC still elsewhere: on the frame of the jump the windows hold nothing of A, so the whole
// image is detected and A is found among the detections C leaves, in that same frame, as the full
// search finds it. Leaving its windows never costs a frame of A.
TEST(FrameProcessor, AToolLeavingItsWindowsIsFoundInTheSameFrame) {
  const nlohmann::json jump = {{"type", "keyframes"}, {"keyframes", {
      {{"time_s", 0.0}, {"position", {100, 0, 1450}}}, {{"time_s", 0.3}, {"position", {100, 0, 1450}}},
      {{"time_s", 0.301}, {"position", {400, 0, 1450}}}, {{"time_s", 1.0}, {"position", {400, 0, 1450}}}}}};
  const nlohmann::json still = {{"type", "keyframes"}, {"keyframes", {
      {{"time_s", 0.0}, {"position", {-150, 40, 1550}}}, {{"time_s", 1.0}, {"position", {-150, 40, 1550}}}}}};
  nlohmann::json description = {{"rig", "paper"}, {"frames", 60}, {"frame_rate_hz", 100}, {"seed", 3u},
                                {"tools", {{{"definition", "ToolA"}, {"motion", jump}},
                                           {{"definition", "ToolC"}, {"motion", still}}}}};
  const Scene scene = ParseScene(description, "", "test scene");
  StereoSimulator simulator(scene);
  const std::vector<ToolDefinition> tools = {PaperTool('A'), PaperTool('B'), PaperTool('C')};
  FrameProcessor windowed(scene.rig, tools, TrackingOptions(true));
  FrameProcessor full(scene.rig, tools, {});
  int windowed_frames = 0;
  for (int i = 0; i < scene.frames; ++i) {
    const SimulatedFrame frame = simulator.Render(i);
    const ProcessedFrame w = windowed.Process(frame.frame);
    const ProcessedFrame f = full.Process(frame.frame);
    windowed_frames += !w.whole_image_detected;
    ASSERT_TRUE(f.tracked.tools[0].visible) << "frame " << i << ": the full search must see ToolA";
    ASSERT_TRUE(w.tracked.tools[0].visible) << "frame " << i;
    EXPECT_LT((*w.tracked.tools[0].tip - frame.state.tracker_from_tool[0] * *tools[0].tip).norm(), 1.0) << "frame " << i;
    EXPECT_EQ(w.tracked.tools[2].visible, f.tracked.tools[2].visible) << "frame " << i;
    if (i == 31) EXPECT_TRUE(w.whole_image_detected) << "the jump's frame needs the whole image";
  }
  EXPECT_GT(windowed_frames, 40) << "ToolA was hardly tracked in windows";
}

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
