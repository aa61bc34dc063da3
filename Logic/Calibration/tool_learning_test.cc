// Tool learning on rendered sequences (StereoSimulator: the scene's tool is the truth, unknown to the
// tracker) and its refusals on hand-made marker sets.
#include "Calibration/tool_learning.h"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <iostream>
#include <nlohmann/json.hpp>
#include <random>

#include "Geometry/rigid_fit.h"
#include "Geometry/tool_symmetry.h"
#include "Simulation/scene.h"
#include "Simulation/stereo_simulator.h"
#include "Tracking/frame_processor.h"

namespace nir {
namespace {

ToolDefinition Unknown(int markers) {
  nlohmann::json j = {{"name", fmt::format("Made{}", markers)}, {"facing", {0, 0, 1}}, {"tip", {0, -150, -10}}};
  const std::vector<std::vector<double>> all = {{0, 0, 0},   {62, 0, 0},   {14, 47, 0},
                                                {-38, 71, 6}, {58, 93, 2}, {-52, 12, 14}};
  for (int m = 0; m < markers; ++m) j["markers"].push_back(all[m]);
  return ParseToolDefinition(j);
}

Scene ShowScene(const ToolDefinition& tool, int frames, std::uint64_t seed) {
  const nlohmann::json motion = {{"type", "random_facing"}, {"centre", {215, 0, 1400}},
                                 {"extent", {250, 200, 400}}, {"max_angle_deg", 40}};
  const nlohmann::json scene = {{"rig", "paper"}, {"frames", frames}, {"frame_rate_hz", 10}, {"seed", seed},
                                {"tools", {{{"definition", ToolDefinitionToJson(tool)}, {"motion", motion}}}}};
  return ParseScene(scene, "", "learning scene");
}

// The unexplained markers of each rendered frame, as `nirtrack tools --learn` offers them.
LearnedTool LearnFromRendered(const ToolDefinition& truth, int frames) {
  const Scene scene = ShowScene(truth, frames, 21);
  StereoSimulator simulator(scene);
  FrameProcessor processor(scene.rig, {PaperTool('A')});  // a known tool, not in view
  ToolLearner learner;
  const std::vector<Eigen::Vector3d> cameras = {Eigen::Vector3d::Zero(), scene.rig.left_from_right().translation()};
  for (int i = 0; i < frames; ++i) learner.Add(processor.Process(simulator.Render(i).frame).tracked.stray_markers, cameras);
  return learner.Finish(truth.name);
}

// Marker positions after the best rigid alignment of the learned tool onto the truth: RMS, mm.
double AlignedRms(const ToolDefinition& learned, const ToolDefinition& truth, Eigen::Isometry3d* truth_from_learned) {
  double misfit = 0.0;
  const std::vector<int> perm = MatchByDistances(learned.markers, truth.markers, 1.0, &misfit);
  EXPECT_EQ(perm.size(), truth.markers.size());
  std::vector<Eigen::Vector3d> target;
  for (int p : perm) target.push_back(truth.markers[p]);
  const RigidFitResult fit = FitRigid(learned.markers, target);
  *truth_from_learned = fit.target_from_source;
  return fit.rms_mm;
}

double TipRms(const ToolDefinition& tool, const Scene& scene, int* seen) {
  StereoSimulator simulator(scene);
  FrameProcessor processor(scene.rig, {tool});
  double sum_sq = 0.0;
  *seen = 0;
  for (int i = 0; i < scene.frames; ++i) {
    const SimulatedFrame frame = simulator.Render(i);
    const ToolPose pose = processor.Process(frame.frame).tracked.tools[0];
    if (!pose.visible) continue;
    const Eigen::Vector3d true_tip = frame.state.tracker_from_tool[0] * *scene.tools[0].definition.tip;
    sum_sq += (*pose.tip - true_tip).squaredNorm();
    ++*seen;
  }
  return *seen ? std::sqrt(sum_sq / *seen) : 0.0;
}

class LearnRendered : public ::testing::TestWithParam<int> {};

TEST_P(LearnRendered, MarkersWithinFiveHundredthsAndTipAsGoodAsTheTrueFile) {
  const ToolDefinition truth = Unknown(GetParam());
  const LearnedTool learned = LearnFromRendered(truth, 200);
  ASSERT_EQ(learned.tool.markers.size(), truth.markers.size());
  Eigen::Isometry3d truth_from_learned;
  const double rms = AlignedRms(learned.tool, truth, &truth_from_learned);
  double worst_uncertainty = 0.0;
  for (double u : learned.marker_uncertainty_mm) worst_uncertainty = std::max(worst_uncertainty, u);
  // The stated frame: centroid origin, Z toward the cameras (the truth's facing side +Z).
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& m : learned.tool.markers) centroid += m;
  EXPECT_LT((centroid / learned.tool.markers.size()).norm(), 1e-6);
  ASSERT_TRUE(learned.tool.facing);
  EXPECT_GT((truth_from_learned.linear() * *learned.tool.facing).z(), 0.9);
  EXPECT_EQ(learned.tool.min_visible_markers, std::min(4, GetParam()));
  // Tracking a fresh sequence: the learned file (with the true tip carried into its frame, as a pivot
  // would give it) against the true file.
  ToolDefinition with_tip = learned.tool;
  with_tip.tip = truth_from_learned.inverse() * *truth.tip;
  const Scene fresh = ShowScene(truth, 60, 77);
  int seen_true = 0, seen_learned = 0;
  const double tip_true = TipRms(truth, fresh, &seen_true);
  const double tip_learned = TipRms(with_tip, fresh, &seen_learned);
  std::cout << fmt::format(
      "learn {} markers (200 rendered frames, {} views, rotation {:.1f} deg): marker RMS after alignment {:.4f} mm, "
      "largest stated uncertainty {:.4f} mm, fit residual RMS {:.3f} mm; tip RMS over 60 fresh frames: true file "
      "{:.3f} mm ({} seen), learned file {:.3f} mm ({} seen), ratio {:.3f}\n",
      GetParam(), learned.progress.views, learned.progress.rotation_spread_deg, rms, worst_uncertainty,
      learned.rms_residual_mm, tip_true, seen_true, tip_learned, seen_learned, tip_learned / tip_true);
  EXPECT_LT(rms, 0.05);
  EXPECT_GE(seen_learned, seen_true * 9 / 10);
  EXPECT_LE(tip_learned, 1.2 * tip_true);
}

INSTANTIATE_TEST_SUITE_P(FourFiveSix, LearnRendered, ::testing::Values(4, 5, 6));

// Hand-made views: the tool turned and moved, with small noise.
std::vector<std::vector<Eigen::Vector3d>> Views(const std::vector<Eigen::Vector3d>& markers, int count, double max_angle_deg,
                                                unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(-max_angle_deg * M_PI / 180.0, max_angle_deg * M_PI / 180.0);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<std::vector<Eigen::Vector3d>> views;
  for (int i = 0; i < count; ++i) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = (Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitX()) *
                     Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitZ())).toRotationMatrix();
    pose.translation() = Eigen::Vector3d(10.0 * i, 0, 1500);
    std::vector<Eigen::Vector3d> view;
    for (const auto& m : markers) view.push_back(pose * m + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    std::shuffle(view.begin(), view.end(), rng);  // detections come in no particular order
    views.push_back(view);
  }
  return views;
}

std::string RefusalOf(const ToolLearner& learner) {
  try {
    learner.Finish("New");
  } catch (const ToolLearningError& e) {
    return e.what();
  }
  return "";
}

const std::vector<Eigen::Vector3d> kCameras = {Eigen::Vector3d::Zero(), Eigen::Vector3d(430, 0, 0)};

TEST(ToolLearning, HandMadeViewsGiveTheShapeInAnyDetectionOrder) {
  ToolLearner learner;
  for (const auto& view : Views(Unknown(5).markers, 80, 30.0, 1)) learner.Add(view, kCameras);
  EXPECT_TRUE(learner.Done());
  const LearnedTool learned = learner.Finish("New");
  Eigen::Isometry3d unused;
  EXPECT_LT(AlignedRms(learned.tool, Unknown(5), &unused), 0.02);
}

TEST(ToolLearning, RefusesFewerThanThreeMarkers) {
  ToolLearner learner;
  for (const auto& view : Views({{0, 0, 0}, {50, 0, 0}}, 50, 30.0, 2)) learner.Add(view, kCameras);
  EXPECT_NE(RefusalOf(learner).find("fewer than 3 unexplained markers"), std::string::npos) << RefusalOf(learner);
}

TEST(ToolLearning, RefusesMarkersThatDoNotMoveRigidly) {
  // Two three-marker groups moving independently: six markers whose distances keep changing.
  const auto a = Views({{0, 0, 0}, {50, 0, 0}, {0, 40, 0}}, 60, 30.0, 3);
  const auto b = Views({{0, 0, 0}, {35, 20, 0}, {10, 60, 5}}, 60, 30.0, 4);
  ToolLearner learner;
  for (int i = 0; i < 60; ++i) {
    std::vector<Eigen::Vector3d> both = a[i];
    for (const auto& p : b[i]) both.push_back(p + Eigen::Vector3d(150.0 + 3.0 * i, 40, 0));
    learner.Add(both, kCameras);
  }
  EXPECT_NE(RefusalOf(learner).find("do not move rigidly together"), std::string::npos) << RefusalOf(learner);
}

TEST(ToolLearning, RefusesTooLittleRotation) {
  ToolLearner learner;
  for (const auto& view : Views(Unknown(4).markers, 60, 3.0, 5)) learner.Add(view, kCameras);
  EXPECT_FALSE(learner.Done());
  EXPECT_NE(RefusalOf(learner).find("too little rotation"), std::string::npos) << RefusalOf(learner);
}

TEST(ToolLearning, TheLearnedToolIsCaughtCongruentToAKnownOne) {
  // The tool shown is the paper's ToolC (unknown to the learner); the check against the known tools
  // finds it is the same rigid body.
  ToolLearner learner;
  for (const auto& view : Views(PaperTool('C').markers, 60, 30.0, 6)) learner.Add(view, kCameras);
  const LearnedTool learned = learner.Finish("New");
  const ToolSetReport report = CheckToolSet({PaperTool('A'), PaperTool('C'), learned.tool});
  bool caught = false;
  for (const auto& c : report.coincidences) caught = caught || (c.first == "ToolC" && c.second == "New");
  EXPECT_TRUE(caught);
}

TEST(ToolLearning, MatchByDistancesFindsThePermutation) {
  const std::vector<Eigen::Vector3d> reference = Unknown(6).markers;
  const std::vector<Eigen::Vector3d> shuffled = {reference[3], reference[0], reference[5], reference[1], reference[4], reference[2]};
  double misfit = 0.0;
  EXPECT_EQ(MatchByDistances(reference, shuffled, 0.5, &misfit), (std::vector<int>{1, 3, 5, 0, 4, 2}));
  EXPECT_LT(misfit, 1e-9);
  std::vector<Eigen::Vector3d> bent = shuffled;
  bent[0].x() += 5.0;
  EXPECT_TRUE(MatchByDistances(reference, bent, 0.5, &misfit).empty());
}

}  // namespace
}  // namespace nir
