// Tool learning on rendered sequences (StereoSimulator: the scene's tool is the truth, unknown to the
// tracker) and its refusals on hand-made marker sets.
#include "Calibration/tool_learning.h"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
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

// A needle guide with NDI 8700248's spacing (0, 50, 105 mm), tip 120 mm before the first marker.
ToolDefinition UnknownGuide() {
  return ParseToolDefinition(nlohmann::json::parse(
      R"({"name": "Guide", "dof": 5, "markers": [[0,0,0],[0,0,50],[0,0,105]], "tip": [0,0,-120]})"));
}

// Tip and axis errors of a 5-DOF tool file tracked on a scene whose tool 0 is the truth; the file's
// Z runs along the truth's Z times axis_sign.
struct AxisErrors {
  double tip_rms_mm = 0.0, axis_rms_deg = 0.0, predicted_tip_rms_mm = 0.0;
  int seen = 0;
};
AxisErrors AxisTracking(const ToolDefinition& tool, const Scene& scene, double axis_sign) {
  StereoSimulator simulator(scene);
  FrameProcessor processor(scene.rig, {tool});
  AxisErrors e;
  for (int i = 0; i < scene.frames; ++i) {
    const SimulatedFrame frame = simulator.Render(i);
    const ToolPose pose = processor.Process(frame.frame).tracked.tools[0];
    if (!pose.visible) continue;
    EXPECT_EQ(pose.dof, 5);
    const Eigen::Isometry3d& truth = frame.state.tracker_from_tool[0];
    const Eigen::Vector3d axis = pose.tracker_from_tool.linear().col(2) * axis_sign;
    const double angle = std::acos(std::min(1.0, axis.dot(truth.linear().col(2))));
    e.axis_rms_deg += std::pow(angle * 180.0 / M_PI, 2);
    e.tip_rms_mm += (*pose.tip - truth * *scene.tools[0].definition.tip).squaredNorm();
    e.predicted_tip_rms_mm += pose.tip_error_mm * pose.tip_error_mm;
    ++e.seen;
  }
  if (e.seen == 0) return e;
  e.tip_rms_mm = std::sqrt(e.tip_rms_mm / e.seen);
  e.axis_rms_deg = std::sqrt(e.axis_rms_deg / e.seen);
  e.predicted_tip_rms_mm = std::sqrt(e.predicted_tip_rms_mm / e.seen);
  return e;
}

TEST(LearnRenderedCollinear, ThreeMarkersOnALineGiveAFiveDofToolThatTracksAsTheTrueFile) {
  const ToolDefinition truth = UnknownGuide();
  const LearnedTool learned = LearnFromRendered(truth, 200);
  ASSERT_EQ(learned.tool.dof, 5);
  ASSERT_EQ(learned.tool.markers.size(), 3u);
  EXPECT_EQ(learned.progress.dof, 5);
  EXPECT_FALSE(learned.tool.facing);
  EXPECT_EQ(learned.tool.min_visible_markers, 3);
  // The stated frame: markers on Z, centroid at the origin, Z toward the marker farthest from it.
  double centroid = 0.0, farthest = 0.0;
  for (const auto& m : learned.tool.markers) {
    EXPECT_EQ(m.head<2>().norm(), 0.0);
    centroid += m.z() / 3.0;
    if (std::abs(m.z()) > std::abs(farthest)) farthest = m.z();
  }
  EXPECT_LT(std::abs(centroid), 1e-6);
  EXPECT_GT(farthest, 0.0);
  // Alignment along the axis: z_truth = sign z_learned + shift, the correspondence by distances.
  double misfit = 0.0;
  const std::vector<int> perm = MatchByDistances(learned.tool.markers, truth.markers, 1.0, &misfit);
  ASSERT_EQ(perm.size(), 3u);
  double best_rms = 1e9, sign = 1.0, shift = 0.0;
  for (double s : {1.0, -1.0}) {
    double c = 0.0, sum_sq = 0.0;
    for (int j = 0; j < 3; ++j) c += (truth.markers[perm[j]].z() - s * learned.tool.markers[j].z()) / 3.0;
    for (int j = 0; j < 3; ++j) sum_sq += std::pow(s * learned.tool.markers[j].z() + c - truth.markers[perm[j]].z(), 2);
    if (std::sqrt(sum_sq / 3.0) < best_rms) best_rms = std::sqrt(sum_sq / 3.0), sign = s, shift = c;
  }
  ToolDefinition with_tip = learned.tool;
  with_tip.tip = Eigen::Vector3d(0.0, 0.0, (truth.tip->z() - shift) * sign);
  const Scene fresh = ShowScene(truth, 60, 77);
  const AxisErrors of_truth = AxisTracking(truth, fresh, 1.0);
  const AxisErrors of_learned = AxisTracking(with_tip, fresh, sign);
  std::cout << fmt::format(
      "learn a 3-marker line (0, 50, 105 mm; 200 rendered frames, {} views, axis turned {:.1f} deg): marker RMS along "
      "the axis after alignment {:.4f} mm, largest stated uncertainty {:.4f} mm, fit residual RMS {:.3f} mm; over 60 "
      "fresh frames: true file tip RMS {:.3f} mm, axis RMS {:.4f} deg ({} seen); learned file tip RMS {:.3f} mm, axis "
      "RMS {:.4f} deg ({} seen), tip ratio {:.3f}; predicted tip error RMS {:.3f} mm (true file)\n",
      learned.progress.views, learned.progress.rotation_spread_deg, best_rms,
      *std::max_element(learned.marker_uncertainty_mm.begin(), learned.marker_uncertainty_mm.end()),
      learned.rms_residual_mm, of_truth.tip_rms_mm, of_truth.axis_rms_deg, of_truth.seen, of_learned.tip_rms_mm,
      of_learned.axis_rms_deg, of_learned.seen, of_learned.tip_rms_mm / of_truth.tip_rms_mm,
      of_truth.predicted_tip_rms_mm);
  EXPECT_LT(best_rms, 0.05);
  ASSERT_GT(of_truth.seen, 0);
  EXPECT_GE(of_learned.seen, of_truth.seen * 9 / 10);
  EXPECT_LE(of_learned.tip_rms_mm, 1.2 * of_truth.tip_rms_mm);
  EXPECT_LT(of_learned.axis_rms_deg, 0.1);
  // The predicted tip error of a 5-DOF tool (target_registration_error.h) is of the measured size.
  EXPECT_GT(of_truth.predicted_tip_rms_mm, 0.5 * of_truth.tip_rms_mm);
  EXPECT_LT(of_truth.predicted_tip_rms_mm, 2.0 * of_truth.tip_rms_mm);
}

// The tip by pivoting: the truth pivots about its tip (a second rendered sequence), tracked with the
// learned file (no tip); the learned tool's poses go to the pivot (PivotTip).
PivotResult PivotRendered(const ToolDefinition& truth, ToolDefinition* learned) {
  const nlohmann::json motion = {{"type", "pivot"}, {"tip", {215, 0, 1350}}, {"max_angle_deg", 30}, {"period_s", 4}};
  const nlohmann::json scene_json = {{"rig", "paper"}, {"frames", 120}, {"frame_rate_hz", 10}, {"seed", 5},
                                     {"tools", {{{"definition", ToolDefinitionToJson(truth)}, {"motion", motion}}}}};
  const Scene scene = ParseScene(scene_json, "", "pivot scene");
  StereoSimulator simulator(scene);
  FrameProcessor processor(scene.rig, {*learned});
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < scene.frames; ++i) {
    const ToolPose pose = processor.Process(simulator.Render(i).frame).tracked.tools[0];
    if (pose.visible) poses.push_back(pose.tracker_from_tool);
  }
  return PivotTip(learned, poses);
}

TEST(LearnRenderedPivot, TheLearnedToolsTipFromItsPivotAgainstTheTruth) {
  // 6-DOF: the 4-marker tool, the true tip carried into the learned frame by the marker alignment.
  const ToolDefinition truth = Unknown(4);
  LearnedTool learned = LearnFromRendered(truth, 200);
  Eigen::Isometry3d truth_from_learned;
  AlignedRms(learned.tool, truth, &truth_from_learned);
  const PivotResult six = PivotRendered(truth, &learned.tool);
  const double six_error = (*learned.tool.tip - truth_from_learned.inverse() * *truth.tip).norm();
  // 5-DOF: the guide, its tip on the learned axis.
  const ToolDefinition guide = UnknownGuide();
  LearnedTool line = LearnFromRendered(guide, 200);
  double misfit = 0.0;
  const std::vector<int> perm = MatchByDistances(line.tool.markers, guide.markers, 1.0, &misfit);
  ASSERT_EQ(perm.size(), 3u);
  // z_truth = sign z_learned + shift, from the two end markers' correspondence.
  const double sign = (guide.markers[perm[2]].z() - guide.markers[perm[0]].z()) *
                                  (line.tool.markers[2].z() - line.tool.markers[0].z()) > 0 ? 1.0 : -1.0;
  double shift = 0.0;
  for (int j = 0; j < 3; ++j) shift += (guide.markers[perm[j]].z() - sign * line.tool.markers[j].z()) / 3.0;
  const PivotResult five = PivotRendered(guide, &line.tool);
  ASSERT_TRUE(line.tool.tip);
  const double five_error = std::abs(line.tool.tip->z() - (guide.tip->z() - shift) * sign);
  EXPECT_EQ(line.tool.tip->head<2>().norm(), 0.0);
  std::cout << fmt::format(
      "pivot after learning (120 rendered frames pivoting up to 30 deg): 4-marker tool tip error {:.3f} mm vs truth "
      "({} poses, pivot RMS {:.3f} mm); 3-marker line tip error along the axis {:.3f} mm ({} poses, pivot RMS {:.3f} mm)\n",
      six_error, six.poses_used, six.rms_mm, five_error, five.poses_used, five.rms_mm);
  EXPECT_LT(six_error, 0.5);
  EXPECT_LT(five_error, 0.5);
}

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

TEST(ToolLearning, HandMadeViewsOfALineGiveItsSpacing) {
  ToolLearner learner;
  for (const auto& view : Views({{0, 0, 0}, {0, 0, 50}, {0, 0, 105}}, 80, 30.0, 7)) learner.Add(view, kCameras);
  EXPECT_TRUE(learner.Done());
  const LearnedTool learned = learner.Finish("Line");
  ASSERT_EQ(learned.tool.dof, 5);
  std::vector<double> z;
  for (const auto& m : learned.tool.markers) z.push_back(m.z());
  std::sort(z.begin(), z.end());
  // Centred spacing 0, 50, 105: centroid 155/3; the farthest marker (105) on +Z.
  EXPECT_NEAR(z[0], -155.0 / 3.0, 0.02);
  EXPECT_NEAR(z[1], 50.0 - 155.0 / 3.0, 0.02);
  EXPECT_NEAR(z[2], 105.0 - 155.0 / 3.0, 0.02);
}

TEST(ToolLearning, RefusesALineThatDoesNotTurn) {
  // Turned about the line only: its axis stays put, so the tip along it could not be told apart.
  std::mt19937 rng(8);
  std::normal_distribution<double> noise(0.0, 0.05);
  ToolLearner learner;
  for (int i = 0; i < 60; ++i) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d::UnitX()).toRotationMatrix();
    pose.translation() = Eigen::Vector3d(5.0 * i, 0, 1500);
    std::vector<Eigen::Vector3d> view;
    for (double z : {0.0, 50.0, 105.0}) view.push_back(pose * Eigen::Vector3d(z, 0, 0) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    learner.Add(view, kCameras);
  }
  EXPECT_NE(RefusalOf(learner).find("too little rotation: the views turn their line"), std::string::npos) << RefusalOf(learner);
}

TEST(ToolLearning, RefusesTooFewViews) {
  ToolLearner learner;
  for (const auto& view : Views(Unknown(4).markers, 20, 30.0, 9)) learner.Add(view, kCameras);
  EXPECT_NE(RefusalOf(learner).find("only 20 views of the 4 markers, at least 30 needed"), std::string::npos)
      << RefusalOf(learner);
}

TEST(ToolLearning, RefusesAConstellationThatIsNoValidTool) {
  // Two spheres 6 mm apart: closer than one marker diameter.
  ToolLearner learner;
  for (const auto& view : Views({{0, 0, 0}, {6, 0, 0}, {14, 47, 0}, {-38, 71, 6}}, 40, 30.0, 10)) learner.Add(view, kCameras);
  EXPECT_NE(RefusalOf(learner).find("the learned constellation is no valid tool"), std::string::npos) << RefusalOf(learner);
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
