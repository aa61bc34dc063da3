// A 5-DOF tool (three collinear markers, NDI 8700248's spacing) tracked end to end on rendered images
// (StereoSimulator: the renderer's truth is independent of detection, recognition and the axis fit):
// position and axis against the truth, always reported as 5-DOF, with the roll by the published rule.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <iostream>
#include <nlohmann/json.hpp>

#include "Geometry/axis_pose.h"
#include "Simulation/scene.h"
#include "Simulation/stereo_simulator.h"
#include "Tracking/frame_processor.h"

namespace nir {
namespace {

ToolDefinition Guide() {
  return ParseToolDefinition(nlohmann::json::parse(
      R"({"name": "Guide", "dof": 5, "markers": [[0,0,0],[0,0,50],[0,0,105]], "tip": [0,0,-120]})"));
}

TEST(AxisToolTracking, CollinearToolIsTrackedAsFiveDofAgainstTheTruth) {
  nlohmann::json motion = {{"type", "random_facing"}, {"centre", {215, 0, 1500}},
                           {"extent", {300, 260, 600}}, {"max_angle_deg", 45}};
  nlohmann::json scene_json = {{"rig", "paper"}, {"frames", 40}, {"frame_rate_hz", 10}, {"seed", 9u},
                               {"tools", {{{"definition", ToolDefinitionToJson(Guide())}, {"motion", motion}},
                                          {{"definition", "ToolA"}, {"motion", motion}}}}};
  // The scene turns a side of the guide's line toward the rig (Simulation/scene.h), as a hand holds it.
  const Scene scene = ParseScene(scene_json, "", "5-DOF test scene");
  StereoSimulator simulator(scene);
  const std::vector<ToolDefinition> tools = {Guide(), PaperTool('A')};
  FrameProcessor processor(scene.rig, tools);
  std::vector<double> axis_errors_deg, position_errors_mm, tip_errors_mm;
  int all_seen = 0;
  for (int i = 0; i < scene.frames; ++i) {
    const SimulatedFrame frame = simulator.Render(i);
    const ProcessedFrame processed = processor.Process(frame.frame);
    const ToolPose& out = processed.tracked.tools[0];
    EXPECT_EQ(out.dof, 5) << "frame " << i;
    EXPECT_EQ(processed.tracked.tools[1].dof, 6);
    const Eigen::Isometry3d& truth = frame.state.tracker_from_tool[0];
    const bool seen = frame.truth.tools[0].visible;
    all_seen += seen;
    if (!out.visible) continue;
    const Eigen::Vector3d true_axis = truth.linear().col(2);
    const Eigen::Vector3d axis = out.tracker_from_tool.linear().col(2);
    axis_errors_deg.push_back(std::acos(std::min(1.0, axis.dot(true_axis))) * 180.0 / M_PI);
    position_errors_mm.push_back((out.tracker_from_tool.translation() - truth.translation()).norm());
    tip_errors_mm.push_back((*out.tip - truth * *Guide().tip).norm());
    // The roll is the published rule's, not the tool's.
    EXPECT_LT((out.tracker_from_tool.linear() - AxisRotation(axis)).norm(), 1e-9);
    EXPECT_LT(axis_errors_deg.back(), 0.5) << "frame " << i;
    EXPECT_LT(position_errors_mm.back(), 0.5) << "frame " << i;
  }
  ASSERT_FALSE(axis_errors_deg.empty());
  const auto rms = [](const std::vector<double>& v) {
    double s = 0.0;
    for (double x : v) s += x * x;
    return std::sqrt(s / v.size());
  };
  std::cout << fmt::format(
      "5-DOF guide (0, 50, 105 mm): tracked in {} of {} frames ({} with all markers seen in both views); "
      "axis error RMS {:.3f} deg, max {:.3f} deg; origin error RMS {:.3f} mm, max {:.3f} mm; tip (120 mm "
      "before the first marker) RMS {:.3f} mm, max {:.3f} mm\n",
      axis_errors_deg.size(), scene.frames, all_seen, rms(axis_errors_deg),
      *std::max_element(axis_errors_deg.begin(), axis_errors_deg.end()), rms(position_errors_mm),
      *std::max_element(position_errors_mm.begin(), position_errors_mm.end()), rms(tip_errors_mm),
      *std::max_element(tip_errors_mm.begin(), tip_errors_mm.end()));
  EXPECT_GE(static_cast<int>(axis_errors_deg.size()), all_seen * 3 / 4);
}

TEST(AxisToolTracking, AFiveDofToolCannotBeTheReference) {
  FrameProcessorOptions options;
  options.pose.reference_tool = "Guide";
  EXPECT_THROW(FrameProcessor(PaperRig(), {Guide(), PaperTool('A')}, options), std::invalid_argument);
}

}  // namespace
}  // namespace nir
