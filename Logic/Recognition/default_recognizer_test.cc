// Default recognizer against synthetic truth: markers projected through the paper's rig with Gaussian
// centre noise; the expected identities and assignments follow from the tool geometry (docs in each
// test), never from the recognizer.
#include "Recognition/default_recognizer.h"

#include <gtest/gtest.h>

#include <random>

#include "Geometry/rigid_fit.h"
#include "Testing/recognition_test_scenes.h"
#include "Recognition/stereo_candidates.h"
#include "Testing/random_draws.h"

namespace nir {
namespace {

using testing::CheckAgainstTruth;
using testing::FacingPose;
using testing::FindMatch;
using testing::MergeWithAGlint;
using testing::TurnedOver;

class DefaultRecognizerTest : public ::testing::Test {
 protected:
  DefaultRecognizerTest() : rig_(PaperRig()), tools_{PaperTool('A'), PaperTool('B'), PaperTool('C')} {}

  SyntheticFrame Frame(const SyntheticScene& scene, double noise_px = 0.05, int glints = 0,
                       double max_view_angle = 85.0) {
    SyntheticOptions options;
    options.noise_px = noise_px;
    options.glints_per_view = glints;
    options.max_view_angle_deg = max_view_angle;
    return MakeSyntheticFrame(rig_, tools_, scene, options, rng_);
  }
  SyntheticScene Scene(std::vector<std::optional<Eigen::Isometry3d>> poses) {
    SyntheticScene scene;
    scene.tracker_from_tool = std::move(poses);
    scene.tracker_from_tool.resize(tools_.size());
    return scene;
  }
  // Max distance between the fitted markers and the true ones.
  double PoseError(const ToolMatch& match, int tool, const Eigen::Isometry3d& truth) {
    double worst = 0.0;
    for (std::size_t m = 0; m < match.markers.size(); ++m)
      if (match.markers[m].point)
        worst = std::max(worst, (*match.markers[m].point - truth * tools_[tool].markers[m]).norm());
    return worst;
  }

  // A point given relative to the middle of the baseline, where both cameras see most.
  Eigen::Vector3d Centre(double x, double y, double z) const {
    return Eigen::Vector3d(0.5 * rig_.left_from_right().translation().x() + x, y, z);
  }

  StereoRig rig_;
  std::vector<ToolDefinition> tools_;
  std::mt19937 rng_{42};
};

TEST_F(DefaultRecognizerTest, FindsEachPaperToolFacingTheRig) {
  DefaultRecognizer recognizer(rig_, tools_);
  for (int t = 0; t < 3; ++t) {
    std::vector<std::optional<Eigen::Isometry3d>> poses(3);
    const Eigen::Isometry3d pose = FacingPose(Centre(30.0 * t, -20.0, 1500.0), 25.0 * t, 20.0, -15.0);
    poses[t] = pose;
    const SyntheticFrame frame = Frame(Scene(poses));
    const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
    ASSERT_EQ(matches.tools.size(), 1u) << "tool " << t;
    ASSERT_EQ(matches.tools[0].tool, t);
    EXPECT_EQ(CheckAgainstTruth(matches.tools[0], frame, t), 6);
    EXPECT_LT(PoseError(matches.tools[0], t, pose), 1.0);
    EXPECT_TRUE(matches.stray_markers.empty());
  }
}

TEST_F(DefaultRecognizerTest, NoToolAtAllGivesOnlyStrayMarkers) {
  DefaultRecognizer recognizer(rig_, tools_);
  SyntheticScene scene = Scene({});
  scene.loose_spheres = {Centre(-200, 0, 1400), Centre(150, 100, 1600), Centre(0, -150, 1300),
                         Centre(250, 200, 1750)};
  const SyntheticFrame frame = Frame(scene, 0.05, 5);
  const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
  EXPECT_TRUE(matches.tools.empty());
  // Every loose sphere is among the strays (within a millimetre).
  for (const Eigen::Vector3d& sphere : scene.loose_spheres) {
    double nearest = 1e9;
    for (const auto& p : matches.stray_markers) nearest = std::min(nearest, (p - sphere).norm());
    EXPECT_LT(nearest, 1.0);
  }
  const FrameMatches empty = recognizer.Recognize({}, {});
  EXPECT_TRUE(empty.tools.empty());
  EXPECT_TRUE(empty.stray_markers.empty());
}

// Spheres are seen only from the facing side; a planar tool seen from behind is its own mirror image.
// A turned over has exactly B's marker layout facing the cameras (A2<->B6, A3<->B5, A5<->B3, A6<->B2):
// with markers visible from both sides the detections are B's, and the recognizer must say B, in the
// pose whose facing points at the rig. C turned over is C again (A2<->A6, A3<->A5).
TEST_F(DefaultRecognizerTest, TellsAFromBFromBothSides) {
  DefaultRecognizer recognizer(rig_, tools_);
  const Eigen::Isometry3d front = FacingPose(Centre(-40, 30, 1450), 40.0, -10.0, 25.0);
  const std::vector<int> flip = {0, 5, 4, 3, 2, 1};
  for (int t : {0, 1}) {
    std::vector<std::optional<Eigen::Isometry3d>> poses(3);
    poses[t] = front;
    const SyntheticFrame seen_front = Frame(Scene(poses));
    FrameMatches matches = recognizer.Recognize(seen_front.left, seen_front.right);
    ASSERT_EQ(matches.tools.size(), 1u);
    EXPECT_EQ(matches.tools[0].tool, t);
    EXPECT_EQ(CheckAgainstTruth(matches.tools[0], seen_front, t), 6);

    poses[t] = TurnedOver(front);
    const SyntheticFrame seen_back = Frame(Scene(poses), 0.05, 0, 180.0);
    matches = recognizer.Recognize(seen_back.left, seen_back.right);
    ASSERT_EQ(matches.tools.size(), 1u);
    const int other = 1 - t;
    EXPECT_EQ(matches.tools[0].tool, other);
    EXPECT_EQ(CheckAgainstTruth(matches.tools[0], seen_back, t, flip), 6);
    EXPECT_LT(PoseError(matches.tools[0], other, front), 1.0);
  }
  std::vector<std::optional<Eigen::Isometry3d>> poses(3);
  poses[2] = TurnedOver(front);
  const SyntheticFrame c_back = Frame(Scene(poses), 0.05, 0, 180.0);
  const FrameMatches matches = recognizer.Recognize(c_back.left, c_back.right);
  ASSERT_EQ(matches.tools.size(), 1u);
  EXPECT_EQ(matches.tools[0].tool, 2);
  EXPECT_EQ(CheckAgainstTruth(matches.tools[0], c_back, 2, flip), 6);
  EXPECT_LT(PoseError(matches.tools[0], 2, front), 1.0);
}

// One hidden marker. A without A3 is unique. A without A5 is C without A5 (the two differ only in A5),
// so with A, B and C configured nothing may be reported; with A alone, A is found.
TEST_F(DefaultRecognizerTest, HiddenMarker) {
  const Eigen::Isometry3d pose = FacingPose(Centre(20, -10, 1600), -30.0, 15.0, 10.0);
  DefaultRecognizer recognizer(rig_, tools_);
  for (int hidden : {0, 1, 2, 3, 5}) {
    SyntheticScene scene = Scene({pose});
    scene.hidden = {{0, hidden}};
    const SyntheticFrame frame = Frame(scene);
    const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
    ASSERT_EQ(matches.tools.size(), 1u) << "hidden " << hidden;
    EXPECT_EQ(matches.tools[0].tool, 0);
    EXPECT_EQ(CheckAgainstTruth(matches.tools[0], frame, 0), 5);
    EXPECT_FALSE(matches.tools[0].markers[hidden].point.has_value());
  }
  SyntheticScene scene = Scene({pose});
  scene.hidden = {{0, 4}};
  const SyntheticFrame frame = Frame(scene);
  EXPECT_TRUE(recognizer.Recognize(frame.left, frame.right).tools.empty());
  DefaultRecognizer only_a(rig_, {tools_[0]});
  const FrameMatches matches = only_a.Recognize(frame.left, frame.right);
  ASSERT_EQ(matches.tools.size(), 1u);
  EXPECT_EQ(CheckAgainstTruth(matches.tools[0], frame, 0), 5);
}

// A marker seen by one camera only settles a look-alike: B without A3 is C without A3, so with A3
// hidden from both cameras neither may be reported (both predict their A3 in plain sight); with A3
// merged with a glint in the right view and seen in the left, B's A3 is where the left view shows a
// sphere and C's is not, so B is reported, A3 with its left detection and ray only.
TEST_F(DefaultRecognizerTest, MarkerSeenByOneCameraSettlesALookAlike) {
  const Eigen::Isometry3d pose = FacingPose(Centre(-20, 10, 1550), 20.0, -10.0, 30.0);
  DefaultRecognizer recognizer(rig_, tools_);
  SyntheticScene scene = Scene({std::nullopt, pose});
  scene.hidden = {{1, 2}};
  SyntheticFrame frame = Frame(scene, 0.02);
  EXPECT_TRUE(recognizer.Recognize(frame.left, frame.right).tools.empty());

  frame = Frame(Scene({std::nullopt, pose}), 0.02);
  MergeWithAGlint(1, 1, 2, &frame);
  const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
  ASSERT_EQ(matches.tools.size(), 1u);
  EXPECT_EQ(matches.tools[0].tool, 1);
  EXPECT_EQ(CheckAgainstTruth(matches.tools[0], frame, 1), 5);
  const MarkerMatch& a3 = matches.tools[0].markers[2];
  EXPECT_GE(a3.left, 0);
  EXPECT_EQ(a3.right, -1);
  ASSERT_TRUE(a3.ray.has_value());
  EXPECT_FALSE(a3.point.has_value());
  // The ray passes within a tenth of a millimetre of the true marker.
  const Eigen::Vector3d to_marker = pose * tools_[1].markers[2] - a3.ray->origin;
  EXPECT_LT((to_marker - to_marker.dot(a3.ray->direction) * a3.ray->direction).norm(), 0.1);
}

// A marker both cameras show but off centre in one view (a touching glint pulled the right centre
// 0.4 px sideways): its pair is beyond the marker gate, so C has five markers, as B without A3 has.
// With glints where B's A3 would be (so that neither look-alike is refuted), both views showing a
// sphere where C's A3 belongs settles it for C; the off-centre marker gives no ray.
TEST_F(DefaultRecognizerTest, MarkerSeenOffCentreByBothCamerasSettlesALookAlike) {
  const Eigen::Isometry3d pose = FacingPose(Centre(10, 20, 1500), -20.0, 10.0, 15.0);
  DefaultRecognizer recognizer(rig_, tools_);
  SyntheticFrame frame = Frame(Scene({std::nullopt, std::nullopt, pose}), 0.02);
  bool moved = false;
  for (std::size_t d = 0; d < frame.right_owner.size(); ++d)
    if (frame.right_owner[d].tool == 2 && frame.right_owner[d].marker == 2) {
      frame.right.markers[d].pixel.x() += 0.4;
      frame.right.markers[d].normalized = *rig_.right.PixelToNormalized(frame.right.markers[d].pixel);
      moved = true;
    }
  ASSERT_TRUE(moved);
  // Glints where B's A3 would be, in both views, so that its absence is explained too.
  const Eigen::Vector3d b_a3 = pose * tools_[1].markers[2];
  for (int view = 0; view < 2; ++view) {
    const auto pixel = view == 0 ? rig_.left.Project(b_a3) : rig_.right.Project(rig_.right_from_left * b_a3);
    ASSERT_TRUE(pixel.has_value());
    RejectedRegion glint;
    glint.pixel = *pixel;
    glint.bounding_box = cv::Rect(static_cast<int>(pixel->x()) - 10, static_cast<int>(pixel->y()) - 4, 20, 8);
    glint.reason = RejectReason::kNotRound;
    (view == 0 ? frame.left : frame.right).rejected.push_back(glint);
  }
  const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
  ASSERT_EQ(matches.tools.size(), 1u);
  EXPECT_EQ(matches.tools[0].tool, 2);
  EXPECT_EQ(CheckAgainstTruth(matches.tools[0], frame, 2), 5);
  EXPECT_FALSE(matches.tools[0].markers[2].point.has_value());
  EXPECT_FALSE(matches.tools[0].markers[2].ray.has_value());
}

// Three markers in both views and three each in one view only (merged with glints in the other): the
// tool is found from the three with the others confirming it. The same three without the one-view
// detections stay below the minimum of four, and so does a loose triangle of spheres.
TEST_F(DefaultRecognizerTest, ThreeMarkersInBothViewsAndThreeInOne) {
  const Eigen::Isometry3d pose = FacingPose(Centre(30, -20, 1500), -15.0, 20.0, -40.0);
  DefaultRecognizer recognizer(rig_, tools_);
  SyntheticFrame frame = Frame(Scene({std::nullopt, pose}), 0.02);
  MergeWithAGlint(1, 1, 0, &frame);
  MergeWithAGlint(0, 1, 2, &frame);
  MergeWithAGlint(1, 1, 5, &frame);
  const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
  ASSERT_EQ(matches.tools.size(), 1u);
  EXPECT_EQ(matches.tools[0].tool, 1);
  EXPECT_EQ(CheckAgainstTruth(matches.tools[0], frame, 1), 3);
  int rays = 0;
  for (const auto& m : matches.tools[0].markers) rays += m.ray.has_value();
  EXPECT_EQ(rays, 3);

  for (int marker : {0, 2, 5}) MergeWithAGlint(marker == 2 ? 1 : 0, 1, marker, &frame);
  EXPECT_TRUE(recognizer.Recognize(frame.left, frame.right).tools.empty());
}

// Below the minimum (two hidden of six, default minimum 4 is still met; three hidden is not).
// {A1..A4} is ambiguous even for A alone: a quarter turn about A1 maps it onto {A1, A4, A5, A6}.
TEST_F(DefaultRecognizerTest, TooFewOrAmbiguousMarkersAreNotReported) {
  const Eigen::Isometry3d pose = FacingPose(Centre(0, 0, 1500), 10.0, 5.0, 5.0);
  DefaultRecognizer only_a(rig_, {tools_[0]});
  SyntheticScene scene = Scene({pose});
  scene.tracker_from_tool.resize(1);
  scene.hidden = {{0, 4}, {0, 5}};
  SyntheticFrame frame = MakeSyntheticFrame(rig_, {tools_[0]}, scene, {}, rng_);
  EXPECT_TRUE(only_a.Recognize(frame.left, frame.right).tools.empty());
  scene.hidden = {{0, 2}, {0, 4}, {0, 5}};
  frame = MakeSyntheticFrame(rig_, {tools_[0]}, scene, {}, rng_);
  EXPECT_TRUE(only_a.Recognize(frame.left, frame.right).tools.empty());
  // Two hidden that leave a unique set: A1, A3 hidden leaves {A2, A4, A5, A6}.
  scene.hidden = {{0, 0}, {0, 2}};
  frame = MakeSyntheticFrame(rig_, {tools_[0]}, scene, {}, rng_);
  const FrameMatches matches = only_a.Recognize(frame.left, frame.right);
  ASSERT_EQ(matches.tools.size(), 1u);
  EXPECT_EQ(CheckAgainstTruth(matches.tools[0], frame, 0), 4);
}

// Two tools side by side at the same height: their markers share epipolar planes (ghost pairs).
TEST_F(DefaultRecognizerTest, TwoToolsSideBySideWithGhosts) {
  DefaultRecognizer recognizer(rig_, tools_);
  const Eigen::Isometry3d a = FacingPose(Centre(-160, 0, 1500)), c = FacingPose(Centre(160, 0, 1500));
  const SyntheticFrame frame = Frame(Scene({a, std::nullopt, c}));
  CandidateOptions options;
  options.epipolar_tolerance_px = rig_.epipolar_tolerance_px();
  const auto candidates = FindStereoCandidates(rig_, frame.left, frame.right, options);
  EXPECT_GT(candidates.size(), 12u + 6u) << "the scene should contain ghost pairs";
  const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
  ASSERT_EQ(matches.tools.size(), 2u);
  EXPECT_EQ(matches.tools[0].tool, 0);
  EXPECT_EQ(matches.tools[1].tool, 2);
  EXPECT_EQ(CheckAgainstTruth(matches.tools[0], frame, 0), 6);
  EXPECT_EQ(CheckAgainstTruth(matches.tools[1], frame, 2), 6);
  EXPECT_LT(PoseError(matches.tools[0], 0, a), 1.0);
  EXPECT_LT(PoseError(matches.tools[1], 2, c), 1.0);
}

// Many markers on one epipolar plane: a tool with its hypotenuse along the baseline and loose spheres
// on the same plane; every true marker pairs with several wrong partners.
TEST_F(DefaultRecognizerTest, GhostConfigurationOnOneEpipolarPlane) {
  DefaultRecognizer recognizer(rig_, tools_);
  const Eigen::Isometry3d b = FacingPose(Centre(-60, 40, 1500));
  SyntheticScene scene = Scene({std::nullopt, b});
  // Same Y/Z as the hypotenuse A6-A1-A2: the same epipolar plane for a near-rectified rig.
  for (double x : {-250.0, 150.0, 230.0, 330.0}) {
    const double z = 1500.0 + 0.5 * x;
    scene.loose_spheres.push_back(Centre(x, 40.0 * z / 1500.0, z));
  }
  const SyntheticFrame frame = Frame(scene);
  CandidateOptions options;
  options.epipolar_tolerance_px = rig_.epipolar_tolerance_px();
  const auto candidates = FindStereoCandidates(rig_, frame.left, frame.right, options);
  EXPECT_GT(candidates.size(), 10u + 4u) << "the scene should contain ghost pairs";
  const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
  ASSERT_EQ(matches.tools.size(), 1u);
  EXPECT_EQ(matches.tools[0].tool, 1);
  EXPECT_EQ(CheckAgainstTruth(matches.tools[0], frame, 1), 6);
  EXPECT_LT(PoseError(matches.tools[0], 1, b), 1.0);
}

// Half out of view: the tool's x axis toward -u, origin near the left image edge. With only A6 outside
// (x = -70.7 mm) it is found from five markers; with A5 and A6 outside, {A1..A4} is also C1..C4, but
// C's fifth marker would be in view (negative evidence), so it is A.
TEST_F(DefaultRecognizerTest, ToolHalfOutOfView) {
  DefaultRecognizer recognizer(rig_, tools_);
  const double z = 1500.0;
  // The right edge of the left image (the right camera sees beyond it). With a spin of 180 deg the
  // tool's -x (A5, A6) points toward +x in the camera.
  const double right_edge_x =
      (rig_.left.width() - 1.0 - rig_.left.camera_matrix()(0, 2)) / rig_.left.fx() * z;
  auto pose_at = [&](double origin_from_edge_mm) {
    return FacingPose({right_edge_x - origin_from_edge_mm, 0.0, z}, 180.0);
  };
  {
    const Eigen::Isometry3d pose = pose_at(60.0);  // A6 at -10.7 mm: outside; A5 at +12.9: inside
    const SyntheticFrame frame = Frame(Scene({pose}));
    ASSERT_EQ(frame.markers_seen_in_both[0], 5);
    const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
    ASSERT_EQ(matches.tools.size(), 1u);
    EXPECT_EQ(matches.tools[0].tool, 0);
    EXPECT_EQ(CheckAgainstTruth(matches.tools[0], frame, 0), 5);
    EXPECT_FALSE(matches.tools[0].markers[5].point.has_value());
    EXPECT_LT(PoseError(matches.tools[0], 0, pose), 1.0);
  }
  {
    const Eigen::Isometry3d pose = pose_at(30.0);
    const SyntheticFrame frame = Frame(Scene({pose}));
    ASSERT_EQ(frame.markers_seen_in_both[0], 4);
    // A1..A4 are also C1..C4, but C's fifth marker would lie inside both images, in plain sight,
    // where nothing is; A's missing A5 and A6 are beyond the left image's edge. A is the explanation.
    const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
    ASSERT_EQ(matches.tools.size(), 1u);
    EXPECT_EQ(matches.tools[0].tool, 0);
    EXPECT_EQ(CheckAgainstTruth(matches.tools[0], frame, 0), 4);
    EXPECT_LT(PoseError(matches.tools[0], 0, pose), 1.0);
    // The origin 20 mm beyond the edge leaves only A2 and A3 in view: below the minimum of four.
    const SyntheticFrame fewer = Frame(Scene({pose_at(-20.0)}));
    ASSERT_LT(fewer.markers_seen_in_both[0], 4);
    EXPECT_TRUE(recognizer.Recognize(fewer.left, fewer.right).tools.empty());
  }
}

// Negative evidence. A with A5 lost: the remaining five are also C without C5. Lost without a trace
// (covered in both views), both explanations leave a marker unexplained in plain sight: nothing is
// reported. Lost in a blob the detector rejected (merged with a sphere in front, in one view), A's
// absence is explained and C's is not: A is reported.
TEST_F(DefaultRecognizerTest, MissingMarkerInPlainSightRefutesAHypothesis) {
  const Eigen::Isometry3d pose = FacingPose(Centre(-30, 20, 1550), 20.0, -10.0, 15.0);
  DefaultRecognizer recognizer(rig_, tools_);
  SyntheticScene scene = Scene({pose});
  scene.hidden = {{0, 4}};
  SyntheticFrame frame = Frame(scene);
  EXPECT_TRUE(recognizer.Recognize(frame.left, frame.right).tools.empty());

  const auto a5 = rig_.right.Project(rig_.right_from_left * (pose * tools_[0].markers[4]));
  ASSERT_TRUE(a5.has_value());
  RejectedRegion merged;
  merged.bounding_box = cv::Rect(static_cast<int>(a5->x()) - 8, static_cast<int>(a5->y()) - 6, 20, 12);
  merged.pixel = *a5;
  merged.reason = RejectReason::kMerged;
  frame.right.rejected.push_back(merged);
  const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
  ASSERT_EQ(matches.tools.size(), 1u);
  EXPECT_EQ(matches.tools[0].tool, 0);
  EXPECT_EQ(CheckAgainstTruth(matches.tools[0], frame, 0), 5);
  EXPECT_LT(PoseError(matches.tools[0], 0, pose), 1.0);
}

// Global consistency: A without A3 and C without C5, side by side. C's five detections are also A
// without A5, and a tool is in one place only: the interpretation {A here, C there} explains ten
// detections, every other one fewer, so both are reported (tool by tool, each looked ambiguous).
TEST_F(DefaultRecognizerTest, OneToolInOnePlaceResolvesLocalAmbiguity) {
  const Eigen::Isometry3d a = FacingPose(Centre(-130, 0, 1500), 15.0, 10.0, 0.0);
  const Eigen::Isometry3d c = FacingPose(Centre(140, 30, 1650), -40.0, -10.0, 10.0);
  DefaultRecognizer recognizer(rig_, tools_);
  SyntheticScene scene = Scene({a, std::nullopt, c});
  scene.hidden = {{0, 2}, {2, 4}};
  const SyntheticFrame frame = Frame(scene);
  const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
  ASSERT_EQ(matches.tools.size(), 2u);
  EXPECT_EQ(matches.tools[0].tool, 0);
  EXPECT_EQ(matches.tools[1].tool, 2);
  EXPECT_EQ(CheckAgainstTruth(matches.tools[0], frame, 0), 5);
  EXPECT_EQ(CheckAgainstTruth(matches.tools[1], frame, 2), 5);
  EXPECT_LT(PoseError(matches.tools[0], 0, a), 1.0);
  EXPECT_LT(PoseError(matches.tools[1], 2, c), 1.0);
  // C alone without C5: A or C, and nothing tells them apart.
  SyntheticScene alone = Scene({std::nullopt, std::nullopt, c});
  alone.hidden = {{2, 4}};
  const SyntheticFrame c_only = Frame(alone);
  EXPECT_TRUE(recognizer.Recognize(c_only.left, c_only.right).tools.empty());
}

// A detection two tools share: a marker of B sits on the right camera's ray through a marker of A,
// 30 % farther, so in the right view it is hidden behind A's and the one detection there is explained
// by either (each six-marker hypothesis fits exactly). A tool is in one place and a detection explains
// one marker, so the answer is A and B, neither claiming the contested detection for both.
TEST_F(DefaultRecognizerTest, TwoToolsSharingOneDetectionAreBothFound) {
  // B farther, with its topmost marker on the right camera's ray through A's bottommost one (so the two
  // coincide in the right image), its body below, A's above.
  const Eigen::Isometry3d a = FacingPose(Centre(0, -60, 1450), 10.0, 5.0, 0.0);
  Eigen::Isometry3d b = FacingPose(Centre(0, 60, 1900), -15.0, 0.0, 5.0);
  auto extreme = [](const ToolDefinition& tool, const Eigen::Isometry3d& pose, bool lowest) {
    int best = 0;
    for (int m = 1; m < static_cast<int>(tool.markers.size()); ++m) {
      const double y = (pose * tool.markers[m]).y(), y_best = (pose * tool.markers[best]).y();
      if (lowest ? y > y_best : y < y_best) best = m;  // image y points down
    }
    return best;
  };
  const int a_marker = extreme(tools_[0], a, true), b_marker = extreme(tools_[1], b, false);
  const Eigen::Vector3d right_centre = rig_.left_from_right().translation();
  const Eigen::Vector3d a_point = a * tools_[0].markers[a_marker];
  const Eigen::Vector3d b_point = right_centre + 1.3 * (a_point - right_centre);
  b.translation() += b_point - b * tools_[1].markers[b_marker];
  // B's marker hidden in both views by the generator, then given back its left image.
  SyntheticScene scene = Scene({a, b});
  scene.hidden = {{1, b_marker}};
  SyntheticFrame frame = Frame(scene, 0.02);
  ASSERT_EQ(frame.markers_seen_in_both[0], 6);
  ASSERT_EQ(frame.markers_seen_in_both[1], 5);
  MarkerObservation hidden_left;
  hidden_left.pixel = *rig_.left.Project(b_point);
  hidden_left.normalized = *rig_.left.PixelToNormalized(hidden_left.pixel);
  hidden_left.sigma_px = 0.02;
  frame.left.markers.push_back(hidden_left);
  frame.left_owner.push_back({1, b_marker});
  ASSERT_LT((*rig_.right.Project(rig_.right_from_left * b_point) -
             *rig_.right.Project(rig_.right_from_left * a_point)).norm(), 1e-6);
  DefaultRecognizer recognizer(rig_, tools_);
  const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
  ASSERT_EQ(matches.tools.size(), 2u);
  EXPECT_EQ(matches.tools[0].tool, 0);
  EXPECT_EQ(matches.tools[1].tool, 1);
  EXPECT_LT(PoseError(matches.tools[0], 0, a), 1.0);
  EXPECT_LT(PoseError(matches.tools[1], 1, b), 1.0);
  EXPECT_GE(CheckAgainstTruth(matches.tools[0], frame, 0), 5);
  // The shared right detection is used by at most one of them.
  int uses = 0;
  for (const auto& tool : matches.tools)
    for (const auto& marker : tool.markers)
      if (marker.right >= 0 && frame.right_owner[marker.right].tool == 0 &&
          frame.right_owner[marker.right].marker == a_marker)
        ++uses;
  EXPECT_LE(uses, 1);
}

// Conflicting detections: a loose sphere exactly where C's A5 would be when A is fully visible makes
// the same detections a complete A and a complete C: neither may be reported. Moved 15 mm away, the
// sphere explains nothing and A is found (C then has only five markers and loses).
TEST_F(DefaultRecognizerTest, ConflictingDetections) {
  DefaultRecognizer recognizer(rig_, tools_);
  const Eigen::Isometry3d a = FacingPose(Centre(0, 20, 1500), 30.0, 10.0, -10.0);
  SyntheticScene scene = Scene({a});
  scene.loose_spheres = {a * tools_[2].markers[4]};
  SyntheticFrame frame = Frame(scene);
  EXPECT_TRUE(recognizer.Recognize(frame.left, frame.right).tools.empty());
  scene.loose_spheres = {a * (tools_[2].markers[4] + Eigen::Vector3d(0, -15, 0))};
  frame = Frame(scene);
  const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
  ASSERT_EQ(matches.tools.size(), 1u);
  EXPECT_EQ(matches.tools[0].tool, 0);
  EXPECT_EQ(CheckAgainstTruth(matches.tools[0], frame, 0), 6);
  EXPECT_EQ(matches.stray_markers.size(), 1u);
}

// A rival stays a rival after its tool was found ambiguous elsewhere. A with A5, A6 hidden shows
// {A1..A4}, which A (a quarter turn) and C explain equally: A and C are ambiguous. C with A1, A3 hidden
// shows {A2, A4, A5, A6}, which B explains as well as C: with C undecided, B must not be reported.
TEST_F(DefaultRecognizerTest, AmbiguousToolStillBlocksItsLookAlike) {
  DefaultRecognizer recognizer(rig_, tools_);
  SyntheticScene scene =
      Scene({FacingPose(Centre(-170, 0, 1500), 10), std::nullopt, FacingPose(Centre(170, 20, 1550), -30)});
  scene.hidden = {{0, 4}, {0, 5}, {2, 0}, {2, 2}};
  const SyntheticFrame frame = Frame(scene);
  EXPECT_TRUE(recognizer.Recognize(frame.left, frame.right).tools.empty());
}

// Two copies of the same tool: which one is "ToolA" is undecidable, so neither is reported.
TEST_F(DefaultRecognizerTest, TwoCopiesOfOneToolAreNotReported) {
  DefaultRecognizer recognizer(rig_, {tools_[0]});
  SyntheticScene scene;
  scene.tracker_from_tool = {FacingPose(Centre(-180, 0, 1500))};
  SyntheticFrame first = MakeSyntheticFrame(rig_, {tools_[0]}, scene, {}, rng_);
  scene.tracker_from_tool = {FacingPose(Centre(180, 50, 1600), 60)};
  SyntheticFrame second = MakeSyntheticFrame(rig_, {tools_[0]}, scene, {}, rng_);
  for (const auto& m : second.left.markers) first.left.markers.push_back(m);
  for (const auto& m : second.right.markers) first.right.markers.push_back(m);
  EXPECT_TRUE(recognizer.Recognize(first.left, first.right).tools.empty());
}

// General tools: random non-planar tools of 3 to 20 markers without facing, 25 at once, plus loose
// spheres. Each must be found with its true assignment.
TEST_F(DefaultRecognizerTest, ManyGeneralTools) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coordinate(-60.0, 60.0);
  std::vector<ToolDefinition> tools;
  for (int t = 0; t < 25; ++t) {
    ToolDefinition tool;
    tool.name = "T" + std::to_string(t);
    const int count = t == 0 ? 3 : (t == 1 ? 20 : 4 + t % 5);
    while (static_cast<int>(tool.markers.size()) < count) {
      const Eigen::Vector3d p = testing::DrawVector3(coordinate, rng).cwiseProduct(Eigen::Vector3d(1.0, 1.0, 0.4));
      bool far = true;
      for (const auto& q : tool.markers) far = far && (p - q).norm() > 25.0;
      if (far) tool.markers.push_back(p);
    }
    tool.min_visible_markers = std::min(count, 4);
    tools.push_back(tool);
  }
  SyntheticScene scene;
  for (int t = 0; t < 25; ++t) {
    const int row = t / 5, column = t % 5;
    scene.tracker_from_tool.push_back(
        FacingPose(Centre(-380.0 + 190.0 * column, -400.0 + 200.0 * row, 2000.0 + 20.0 * column),
                   17.0 * t));
  }
  scene.loose_spheres = {Centre(-300, 100, 1500), Centre(300, 10, 1600), Centre(95, 100, 1900),
                         Centre(-95, -100, 1950)};
  SyntheticOptions options;
  options.max_view_angle_deg = 180.0;
  const SyntheticFrame frame = MakeSyntheticFrame(rig_, tools, scene, options, rng);
  DefaultRecognizer recognizer(rig_, tools);
  const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
  int found = 0;
  for (int t = 0; t < 25; ++t) {
    if (frame.markers_seen_in_both[t] < static_cast<int>(tools[t].markers.size())) continue;
    const ToolMatch* match = FindMatch(matches, t);
    ASSERT_NE(match, nullptr) << "tool " << t;
    EXPECT_EQ(CheckAgainstTruth(*match, frame, t), static_cast<int>(tools[t].markers.size()));
    ++found;
  }
  EXPECT_GE(found, 15);  // the scene keeps most tools fully in both views
  // Whatever is reported (partly seen tools included) is the truth.
  for (const auto& match : matches.tools) CheckAgainstTruth(match, frame, match.tool);
}

TEST_F(DefaultRecognizerTest, MakeRecognizerNamesAndErrors) {
  EXPECT_EQ(MakeRecognizer("default", rig_, tools_)->name(), "default");
  EXPECT_EQ(MakeRecognizer("paper", rig_, tools_)->name(), "paper");
  EXPECT_THROW(MakeRecognizer("magic", rig_, tools_), std::invalid_argument);
  EXPECT_THROW(DefaultRecognizer(rig_, {}), std::invalid_argument);
}

}  // namespace
}  // namespace nir
