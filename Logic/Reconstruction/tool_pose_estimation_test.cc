// Pose from matched markers against hand-built truth: markers moved by a known rigid motion, with
// known perturbations.
#include "Reconstruction/tool_pose_estimation.h"

#include <gtest/gtest.h>

#include <random>
#include "Testing/random_draws.h"

namespace nir {
namespace {

Eigen::Isometry3d TruthPose() {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(2.5, Eigen::Vector3d(0.3, -1.0, 0.2).normalized())).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(120.0, -40.0, 1500.0);
  return pose;
}

ToolMatch MatchOf(const ToolDefinition& tool, const Eigen::Isometry3d& pose) {
  ToolMatch match;
  match.tool = 0;
  for (std::size_t m = 0; m < tool.markers.size(); ++m) {
    MarkerMatch marker;
    marker.left = marker.right = static_cast<int>(m);
    marker.point = pose * tool.markers[m];
    match.markers.push_back(marker);
  }
  return match;
}

TEST(ToolPoseEstimation, ExactMarkersGiveTheTruePoseTipAndZeroFre) {
  const ToolDefinition tool = PaperTool('A');
  const Eigen::Isometry3d truth = TruthPose();
  for (PoseMethod method : {PoseMethod::kRigidFit, PoseMethod::kPaperFrame}) {
    PoseOptions options;
    options.method = method;
    const ToolPose pose = EstimateToolPose(tool, MatchOf(tool, truth), options);
    ASSERT_TRUE(pose.visible) << ToString(method);
    EXPECT_TRUE(pose.tracker_from_tool.isApprox(truth, 1e-6)) << ToString(method);
    ASSERT_TRUE(pose.tip.has_value());
    EXPECT_LT((*pose.tip - truth * *tool.tip).norm(), 1e-6);
    EXPECT_LT(pose.fre_mm, 1e-6);
    EXPECT_EQ(pose.name, "ToolA");
    EXPECT_EQ(pose.markers.size(), 6u);
  }
}

// Noise: the rigid fit of all six markers beats the paper's three-marker frame on the tip.
TEST(ToolPoseEstimation, RigidFitIsMoreAccurateThanThePaperFrameUnderNoise) {
  const ToolDefinition tool = PaperTool('B');
  const Eigen::Isometry3d truth = TruthPose();
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.1);
  double rigid_sq = 0.0, paper_sq = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    ToolMatch match = MatchOf(tool, truth);
    for (auto& m : match.markers) *m.point += testing::DrawVector3(noise, rng);
    PoseOptions rigid, paper;
    paper.method = PoseMethod::kPaperFrame;
    const ToolPose a = EstimateToolPose(tool, match, rigid), b = EstimateToolPose(tool, match, paper);
    ASSERT_TRUE(a.visible && b.visible);
    rigid_sq += (*a.tip - truth * *tool.tip).squaredNorm();
    paper_sq += (*b.tip - truth * *tool.tip).squaredNorm();
  }
  EXPECT_LT(rigid_sq, paper_sq);
}

TEST(ToolPoseEstimation, MarkerBeyondTheGateIsDroppedAndThePoseStaysTrue) {
  const ToolDefinition tool = PaperTool('A');
  const Eigen::Isometry3d truth = TruthPose();
  ToolMatch match = MatchOf(tool, truth);
  *match.markers[2].point += Eigen::Vector3d(0.0, 0.0, 6.0);
  const ToolPose pose = EstimateToolPose(tool, match);
  ASSERT_TRUE(pose.visible);
  EXPECT_FALSE(pose.markers[2].has_value());
  EXPECT_TRUE(pose.tracker_from_tool.isApprox(truth, 1e-6));
  // The paper's frame has no per-marker recovery: the same error makes it not visible.
  PoseOptions paper;
  paper.method = PoseMethod::kPaperFrame;
  EXPECT_FALSE(EstimateToolPose(tool, match, paper).visible);
}

TEST(ToolPoseEstimation, TooFewMarkersOrLargeFreAreNotVisible) {
  const ToolDefinition tool = PaperTool('C');  // min_visible_markers 4
  const Eigen::Isometry3d truth = TruthPose();
  ToolMatch match = MatchOf(tool, truth);
  match.markers[1].point.reset();
  match.markers[4].point.reset();
  EXPECT_TRUE(EstimateToolPose(tool, match).visible);
  match.markers[5].point.reset();
  const ToolPose three = EstimateToolPose(tool, match);
  EXPECT_FALSE(three.visible);
  EXPECT_TRUE(three.markers[0].has_value());  // what was matched is still listed
  // Spread errors of 1.5 mm on every marker (each below the 2 mm gate): FRE above 1 mm.
  ToolMatch noisy = MatchOf(tool, truth);
  for (std::size_t m = 0; m < noisy.markers.size(); ++m)
    *noisy.markers[m].point += Eigen::Vector3d(0, 0, m % 2 ? 1.5 : -1.5);
  EXPECT_FALSE(EstimateToolPose(tool, noisy).visible);
}

TEST(ToolPoseEstimation, TrackedFrameListsEveryToolAndExpressesPosesInTheReference) {
  const std::vector<ToolDefinition> tools{PaperTool('A'), PaperTool('B'), PaperTool('C')};
  const Eigen::Isometry3d a = TruthPose();
  Eigen::Isometry3d c = a;
  c.translation() += Eigen::Vector3d(200, 0, 50);
  FrameMatches matches;
  matches.tools.push_back(MatchOf(tools[0], a));
  ToolMatch match_c = MatchOf(tools[2], c);
  match_c.tool = 2;
  matches.tools.push_back(match_c);
  matches.stray_markers = {Eigen::Vector3d(10, 20, 1400)};

  TrackedFrame frame = BuildTrackedFrame(tools, matches, {}, "0007", 0.25);
  ASSERT_EQ(frame.tools.size(), 3u);
  EXPECT_EQ(frame.frame, "0007");
  EXPECT_DOUBLE_EQ(frame.timestamp, 0.25);
  EXPECT_TRUE(frame.tools[0].visible);
  EXPECT_FALSE(frame.tools[1].visible);
  EXPECT_EQ(frame.tools[1].name, "ToolB");
  EXPECT_TRUE(frame.tools[2].visible);

  PoseOptions relative;
  relative.reference_tool = "ToolA";
  frame = BuildTrackedFrame(tools, matches, relative);
  EXPECT_TRUE(frame.tools[0].tracker_from_tool.isApprox(Eigen::Isometry3d::Identity(), 1e-6));
  EXPECT_TRUE(frame.tools[2].tracker_from_tool.isApprox(a.inverse() * c, 1e-6));
  EXPECT_LT((*frame.tools[2].tip - a.inverse() * c * *tools[2].tip).norm(), 1e-6);
  EXPECT_LT((frame.stray_markers[0] - a.inverse() * Eigen::Vector3d(10, 20, 1400)).norm(), 1e-6);

  relative.reference_tool = "ToolB";  // not seen: nothing is
  frame = BuildTrackedFrame(tools, matches, relative);
  for (const ToolPose& pose : frame.tools) EXPECT_FALSE(pose.visible);
  relative.reference_tool = "Nope";
  EXPECT_THROW(BuildTrackedFrame(tools, matches, relative), std::invalid_argument);
}

TEST(ToolPoseEstimation, MethodNames) {
  EXPECT_EQ(PoseMethodFromString("rigid"), PoseMethod::kRigidFit);
  EXPECT_EQ(PoseMethodFromString("paper"), PoseMethod::kPaperFrame);
  EXPECT_THROW(PoseMethodFromString("kabsch"), std::invalid_argument);
}

}  // namespace
}  // namespace nir

namespace nir {
namespace {

// The tip gate: markers with stereo-like covariances. Small ones give a visible tool whose predicted tip
// error is the propagated one (target_registration_error_test checks the propagation against Monte
// Carlo); ten times larger ones push the predicted tip error past 0.5 mm and the tool is not visible.
// The paper's frame and matches without covariances are not gated.
TEST(ToolPoseEstimation, PredictedTipErrorGatesTheTool) {
  const ToolDefinition tool = PaperTool('A');
  const Eigen::Isometry3d truth = TruthPose();
  // Lateral sigma 0.02 mm, depth sigma 0.08 mm, both times `scale`.
  auto with_covariance = [&](double scale) {
    ToolMatch match = MatchOf(tool, truth);
    const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
    for (auto& m : match.markers)
      m.covariance = scale * scale *
                     (0.02 * 0.02 * (Eigen::Matrix3d::Identity() - z * z.transpose()) + 0.08 * 0.08 * z * z.transpose());
    return match;
  };
  const ToolPose precise = EstimateToolPose(tool, with_covariance(1.0));
  ASSERT_TRUE(precise.visible);
  EXPECT_GT(precise.tip_error_mm, 0.05);
  EXPECT_LT(precise.tip_error_mm, 0.5);
  const ToolPose poor = EstimateToolPose(tool, with_covariance(10.0));
  EXPECT_FALSE(poor.visible);
  EXPECT_FALSE(poor.tip.has_value());
  // Ten times the marker sigma is ten times the predicted tip error (linear propagation).
  PoseOptions ungated;
  ungated.max_tip_error_mm = 0.0;
  const ToolPose poor_ungated = EstimateToolPose(tool, with_covariance(10.0), ungated);
  ASSERT_TRUE(poor_ungated.visible);
  EXPECT_NEAR(poor_ungated.tip_error_mm, 10.0 * precise.tip_error_mm, 1e-9);
  const ToolPose unknown = EstimateToolPose(tool, MatchOf(tool, truth));
  EXPECT_TRUE(unknown.visible);
  EXPECT_EQ(unknown.tip_error_mm, 0.0);
  PoseOptions paper;
  paper.method = PoseMethod::kPaperFrame;
  EXPECT_TRUE(EstimateToolPose(tool, with_covariance(10.0), paper).visible);
}

// Lateral sigma 0.01 mm, depth sigma 0.04 mm along the line of sight from the left camera.
Eigen::Matrix3d StereoCovariance(const Eigen::Vector3d& point) {
  const Eigen::Vector3d d = point.normalized();
  return 0.01 * 0.01 * (Eigen::Matrix3d::Identity() - d * d.transpose()) + 0.04 * 0.04 * d * d.transpose();
}

ToolMatch MatchWithCovariances(const ToolDefinition& tool, const Eigen::Isometry3d& pose) {
  ToolMatch match = MatchOf(tool, pose);
  for (auto& m : match.markers) m.covariance = StereoCovariance(*m.point);
  return match;
}

// Marker m seen by one camera only: its point removed, its ray (through the true marker) given.
void SeenByOneCamera(ToolMatch* match, const ToolDefinition& tool, const Eigen::Isometry3d& pose, int m,
                     const Eigen::Vector3d& camera, const Eigen::Vector3d& miss = Eigen::Vector3d::Zero()) {
  MarkerMatch& marker = match->markers[m];
  marker.point.reset();
  marker.covariance.setZero();
  marker.right = -1;
  marker.ray = ViewRay{camera, (pose * tool.markers[m] + miss - camera).normalized(), 0.02 / 1400.0};
}

// Three markers triangulated, three seen by one camera each (A merged with a glint in the other view):
// the tool's minimum of four is met, and the rays pin the pose: the tip comes out where it is.
TEST(ToolPoseEstimation, MarkersSeenByOneCameraCompleteThreeTriangulatedOnes) {
  const ToolDefinition tool = PaperTool('B');
  const Eigen::Isometry3d truth = TruthPose();
  const Eigen::Vector3d left(0, 0, 0), right(430, 0, 0);
  ToolMatch match = MatchWithCovariances(tool, truth);
  SeenByOneCamera(&match, tool, truth, 0, right);
  SeenByOneCamera(&match, tool, truth, 2, left);
  SeenByOneCamera(&match, tool, truth, 5, right);
  const ToolPose pose = EstimateToolPose(tool, match);
  ASSERT_TRUE(pose.visible);
  EXPECT_LT((*pose.tip - truth * *tool.tip).norm(), 1e-6);
  EXPECT_GT(pose.tip_error_mm, 0.0);
  int points = 0;
  for (const auto& m : pose.markers) points += m.has_value();
  EXPECT_EQ(points, 3);  // only triangulated markers are reported as points
  // Without the rays three markers are below the minimum.
  ToolMatch three = match;
  for (auto& m : three.markers) m.ray.reset();
  EXPECT_FALSE(EstimateToolPose(tool, three).visible);
}

// A ray that misses its marker by 1 mm (its detection pulled off centre) disagrees with the
// triangulated markers and is left out: with five points the pose is theirs; with three points and the
// bad ray the minimum is not met and the tool is not visible.
TEST(ToolPoseEstimation, ARayThatDisagreesIsLeftOut) {
  const ToolDefinition tool = PaperTool('A');
  const Eigen::Isometry3d truth = TruthPose();
  const Eigen::Vector3d right(430, 0, 0);
  const Eigen::Vector3d miss(1.0, 0.0, 0.0);
  ToolMatch five = MatchWithCovariances(tool, truth);
  SeenByOneCamera(&five, tool, truth, 4, right, miss);
  const ToolPose pose = EstimateToolPose(tool, five);
  ASSERT_TRUE(pose.visible);
  EXPECT_LT((*pose.tip - truth * *tool.tip).norm(), 1e-6);

  ToolMatch three = MatchWithCovariances(tool, truth);
  SeenByOneCamera(&three, tool, truth, 1, right);
  SeenByOneCamera(&three, tool, truth, 3, right);
  SeenByOneCamera(&three, tool, truth, 4, right, miss);
  // Two good rays and three points make five: still visible, the bad ray dropped.
  EXPECT_TRUE(EstimateToolPose(tool, three).visible);
  SeenByOneCamera(&three, tool, truth, 3, right, miss);
  // One good ray: four markers needed, three points and one ray left.
  EXPECT_TRUE(EstimateToolPose(tool, three).visible);
  SeenByOneCamera(&three, tool, truth, 1, right, miss);
  EXPECT_FALSE(EstimateToolPose(tool, three).visible);
}

// A precise marker 0.5 mm off in depth (a detection biased by a touching glint, claiming the whole-
// sphere precision) passes the 2 mm marker gate but not the outlier test: it is dropped and the tip
// stays true. Markers within their covariances are all kept.
TEST(ToolPoseEstimation, APreciseOutlierIsDroppedByTheOutlierTest) {
  const ToolDefinition tool = PaperTool('C');
  const Eigen::Isometry3d truth = TruthPose();
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  ToolMatch match = MatchWithCovariances(tool, truth);
  for (auto& m : match.markers) {
    const Eigen::Matrix3d l = m.covariance.llt().matrixL();
    *m.point += l * testing::DrawVector3(normal, rng);
  }
  const ToolPose good = EstimateToolPose(tool, match);
  ASSERT_TRUE(good.visible);
  for (const auto& m : good.markers) EXPECT_TRUE(m.has_value());

  ToolMatch biased = match;
  *biased.markers[3].point += 0.5 * biased.markers[3].point->normalized();
  const ToolPose pose = EstimateToolPose(tool, biased);
  ASSERT_TRUE(pose.visible);
  EXPECT_FALSE(pose.markers[3].has_value());
  EXPECT_LT((*pose.tip - truth * *tool.tip).norm(), 4.0 * pose.tip_error_mm);
  PoseOptions untested;
  untested.reject_marker_outliers = false;
  const ToolPose kept = EstimateToolPose(tool, biased, untested);
  ASSERT_TRUE(kept.visible);
  EXPECT_TRUE(kept.markers[3].has_value());
  EXPECT_GT((*kept.tip - truth * *tool.tip).norm(), (*pose.tip - truth * *tool.tip).norm());
}

// Four triangulated markers, one of them 0.9 mm off along the right camera's line of sight (its left
// detection pulled off centre: the point slides along the right ray), and two markers seen by the
// right camera only. With the rays the outlier is found and dropped, and the three left with the rays
// give the true tip (the three alone, A1, A2, A6, lie on the hypotenuse: the rays fix the pose). In the rendered
// protocol the four passed the test alone and the tip was 2.6 mm off before the rays were tested with
// the points.
TEST(ToolPoseEstimation, RaysExposeAnOutlierThatFourMarkersHide) {
  const ToolDefinition tool = PaperTool('B');
  const Eigen::Isometry3d truth = TruthPose();
  const Eigen::Vector3d right(430, 0, 0);
  ToolMatch match = MatchWithCovariances(tool, truth);
  SeenByOneCamera(&match, tool, truth, 2, right);
  SeenByOneCamera(&match, tool, truth, 4, right);
  const Eigen::Vector3d along_right_ray = (*match.markers[3].point - right).normalized();
  *match.markers[3].point += 0.9 * along_right_ray;
  const ToolPose pose = EstimateToolPose(tool, match);
  ASSERT_TRUE(pose.visible);
  EXPECT_FALSE(pose.markers[3].has_value());
  const double tip_error = (*pose.tip - truth * *tool.tip).norm();
  EXPECT_LT(tip_error, 0.1);
  EXPECT_GT(pose.tip_error_mm, 0.0);
  // The four alone, without the rays, cannot drop it (three would be below the minimum): here the test
  // sees it and the tool is not visible; a smaller offset would pass and pull the tip.
  ToolMatch without_rays = match;
  for (auto& m : without_rays.markers) m.ray.reset();
  const ToolPose four = EstimateToolPose(tool, without_rays);
  EXPECT_FALSE(four.visible && (*four.tip - truth * *tool.tip).norm() < 0.1);
}

}  // namespace
}  // namespace nir
