// Tool learning while tracking, on rendered frames (StereoSimulator: the scene's tool is the truth,
// unknown to the tracker, which knows ToolA): what the tracker thread offers, the user's thread sees
// and finishes; the file written and the check against the known tools.
#include "Calibration/tool_learning_session.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "Geometry/rigid_fit.h"
#include "Simulation/scene.h"
#include "Simulation/stereo_simulator.h"
#include "Tracking/frame_processor.h"

namespace nir {
namespace {

// An unknown four-marker tool (facing +Z).
ToolDefinition Shown() {
  return ParseToolDefinition(nlohmann::json{{"name", "Shown"}, {"facing", {0, 0, 1}},
                                            {"markers", {{0, 0, 0}, {62, 0, 0}, {14, 47, 0}, {-38, 71, 6}}}});
}

Scene ShowTool(int frames) {
  const nlohmann::json motion = {{"type", "random_facing"}, {"centre", {215, 0, 1400}},
                                 {"extent", {250, 200, 400}}, {"max_angle_deg", 40}};
  const nlohmann::json scene = {{"rig", "paper"}, {"frames", frames}, {"frame_rate_hz", 10}, {"seed", 5},
                                {"tools", {{{"definition", ToolDefinitionToJson(Shown())}, {"motion", motion}}}}};
  return ParseScene(scene, "", "learning scene");
}

double AlignedRms(const ToolDefinition& learned, const ToolDefinition& truth) {
  double misfit = 0.0;
  const std::vector<int> perm = MatchByDistances(learned.markers, truth.markers, 1.0, &misfit);
  if (perm.size() != truth.markers.size()) return 1e9;
  std::vector<Eigen::Vector3d> target;
  for (int p : perm) target.push_back(truth.markers[p]);
  return FitRigid(learned.markers, target).rms_mm;
}

TEST(ToolLearningSession, LearnsWhileTheTrackerOffersAndWritesTheFile) {
  const Scene scene = ShowTool(240);
  StereoSimulator simulator(scene);
  FrameProcessor processor(scene.rig, {PaperTool('A')});
  ToolLearningSession session({Eigen::Vector3d::Zero(), scene.rig.left_from_right().translation()}, 2);
  // Not started: frames are not collected.
  session.Offer(processor.Process(simulator.Render(0).frame).tracked.stray_markers);
  EXPECT_FALSE(session.Status().active);
  EXPECT_EQ(session.Status().progress.frames, 0);
  EXPECT_THROW(session.Finish("New"), ToolLearningError);

  session.Start();
  // The tracker's thread offers while this one watches, as the module's timer does.
  std::thread tracker([&] {
    for (int i = 0; i < scene.frames; ++i) session.Offer(processor.Process(simulator.Render(i).frame).tracked.stray_markers);
  });
  int polls = 0;
  while (polls < 1000 && session.Status().progress.frames < scene.frames / 2) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ++polls;
  }
  tracker.join();
  const ToolLearningStatus status = session.Status();
  EXPECT_TRUE(status.active);
  EXPECT_EQ(status.progress.frames, scene.frames / 2);  // one frame in two kept
  EXPECT_EQ(status.progress.marker_count, 4);
  EXPECT_GE(status.progress.views, 100);
  EXPECT_TRUE(status.done);

  const LearnedTool learned = session.Finish("New");
  EXPECT_FALSE(session.Status().active);
  EXPECT_LT(AlignedRms(learned.tool, Shown()), 0.05);

  const std::filesystem::path path = std::filesystem::temp_directory_path() / "nir_learned_New.json";
  WriteLearnedToolFile(learned.tool, path.string());
  const ToolDefinition read = LoadToolDefinition(path.string());
  EXPECT_EQ(read.name, "New");
  ASSERT_EQ(read.markers.size(), learned.tool.markers.size());
  for (std::size_t m = 0; m < read.markers.size(); ++m) EXPECT_LT((read.markers[m] - learned.tool.markers[m]).norm(), 1e-6);
  EXPECT_EQ(read.min_visible_markers, learned.tool.min_visible_markers);
  std::filesystem::remove(path);
  EXPECT_THROW(WriteLearnedToolFile(learned.tool, "/nonexistent-folder/New.json"), ToolFileError);

  // The tool learned is the one shown: against a tool set that holds it, it is caught; against ToolA
  // alone not.
  const LearnedToolCheck against_shown = CheckLearnedTool(learned.tool, {PaperTool('A'), Shown()});
  ASSERT_FALSE(against_shown.findings.empty());
  EXPECT_NE(against_shown.findings[0].find("same rigid body: Shown and New"), std::string::npos)
      << against_shown.findings[0];
  EXPECT_TRUE(CheckLearnedTool(learned.tool, {PaperTool('A')}).findings.empty());
}

TEST(ToolLearningSession, CancelForgetsAndStartBeginsAfresh) {
  ToolLearningSession session({Eigen::Vector3d::Zero(), Eigen::Vector3d(430, 0, 0)}, 1);
  session.Start();
  session.Offer({{0, 0, 1400}, {50, 0, 1400}, {0, 40, 1400}});
  EXPECT_EQ(session.Status().progress.frames, 1);
  session.Cancel();
  EXPECT_FALSE(session.Status().active);
  EXPECT_EQ(session.Status().progress.frames, 0);
  session.Offer({{0, 0, 1400}, {50, 0, 1400}, {0, 40, 1400}});
  EXPECT_EQ(session.Status().progress.frames, 0);
  session.Start();
  EXPECT_EQ(session.Status().progress.frames, 0);
  try {
    session.Finish("New");
    FAIL() << "nothing collected, yet a tool was learned";
  } catch (const ToolLearningError& e) {
    EXPECT_NE(std::string(e.what()).find("fewer than 3"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace nir
