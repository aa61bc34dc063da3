// Tracking mode against the full search and against the simulator's truth (synthetic detections of
// moving tools, Testing/moving_frames.h): the same tools with the same detections, hence the same
// poses; the paper's A and B (one plate, two sides) never swapped; a tool entering found within the
// full-search period; a prediction the frame does not bear out dropped.
#include "Recognition/tracking_mode.h"

#include <gtest/gtest.h>

#include <random>

#include "Testing/moving_frames.h"
#include "Testing/recognition_test_scenes.h"

namespace nir {
namespace {

using testing::FacingPose;
using testing::FindMatch;
using testing::MergeWithAGlint;
using testing::TurnedOver;

// Same tools, each marker from the same detections with the same point, and as many strays.
::testing::AssertionResult SameMatches(const FrameMatches& a, const FrameMatches& b) {
  if (a.tools.size() != b.tools.size())
    return ::testing::AssertionFailure() << a.tools.size() << " tools vs " << b.tools.size();
  for (std::size_t t = 0; t < a.tools.size(); ++t) {
    if (a.tools[t].tool != b.tools[t].tool) return ::testing::AssertionFailure() << "tool " << a.tools[t].tool << " vs " << b.tools[t].tool;
    for (std::size_t m = 0; m < a.tools[t].markers.size(); ++m) {
      const MarkerMatch& x = a.tools[t].markers[m];
      const MarkerMatch& y = b.tools[t].markers[m];
      if (x.left != y.left || x.right != y.right || x.point.has_value() != y.point.has_value() ||
          x.ray.has_value() != y.ray.has_value() || (x.point && (*x.point - *y.point).norm() > 1e-9))
        return ::testing::AssertionFailure() << "tool " << a.tools[t].tool << " marker " << m << " differs";
    }
  }
  if (a.stray_markers.size() != b.stray_markers.size())
    return ::testing::AssertionFailure() << a.stray_markers.size() << " strays vs " << b.stray_markers.size();
  return ::testing::AssertionSuccess();
}

// Every detection a match uses comes from that marker of that tool (DetectionOwner truth).
bool OwnedByTruth(const ToolMatch& match, const SyntheticFrame& frame) {
  for (std::size_t i = 0; i < match.markers.size(); ++i) {
    const MarkerMatch& m = match.markers[i];
    const int marker = static_cast<int>(i);
    if (m.left >= 0 && (frame.left_owner[m.left].tool != match.tool || frame.left_owner[m.left].marker != marker))
      return false;
    if (m.right >= 0 && (frame.right_owner[m.right].tool != match.tool || frame.right_owner[m.right].marker != marker))
      return false;
  }
  return true;
}

class TrackingModeTest : public ::testing::Test {
 protected:
  TrackingModeTest() : rig_(PaperRig()), tools_{PaperTool('A'), PaperTool('B'), PaperTool('C')} {}
  StereoRig rig_;
  std::vector<ToolDefinition> tools_;
};

// The recognition protocol's placements (two of A, B, C at random facing the rig, 1.2-1.8 m, clean and
// with 4 loose spheres and 3 glints per view), each then moving at 1 m/s and 180 deg/s for 10 frames
// at 210 Hz. Every frame, tracking mode reports what a full search of that frame reports.
TEST_F(TrackingModeTest, SameToolsAndPosesAsFullSearchOnTheProtocolsPlacements) {
  for (const bool interference : {false, true}) {
    MotionOptions motion;
    motion.frames = 3000;
    motion.frames_per_placement = 10;
    motion.loose_spheres = interference ? 4 : 0;
    motion.glints_per_view = interference ? 3 : 0;
    motion.seed = interference ? 7 : 5;
    motion.tools_per_placement = 2;  // as in the protocol
    const std::vector<SyntheticFrame> frames = MakeMovingFrames(rig_, tools_, motion);
    TrackingRecognizer tracking(rig_, tools_);
    DefaultRecognizer full(rig_, tools_);
    int differ = 0, tools_found = 0;
    for (std::size_t f = 0; f < frames.size(); ++f) {
      const FrameMatches expected = full.Recognize(frames[f].left, frames[f].right);
      const FrameMatches got = tracking.Recognize(frames[f].left, frames[f].right);
      tools_found += static_cast<int>(expected.tools.size());
      if (SameMatches(got, expected)) continue;
      // Where they differ (a detection the full search leaves to neither of two tools as contested by
      // a pose it does not report, while tracking mode never builds that pose), the tools must be the
      // same and every detection tracking mode assigns must be that marker's.
      ++differ;
      ASSERT_EQ(got.tools.size(), expected.tools.size()) << "frame " << f;
      for (std::size_t t = 0; t < got.tools.size(); ++t) {
        EXPECT_EQ(got.tools[t].tool, expected.tools[t].tool) << "frame " << f;
        EXPECT_TRUE(OwnedByTruth(got.tools[t], frames[f])) << "frame " << f;
      }
    }
    // Rare: a marker the full search leaves to neither tool as contested.
    EXPECT_LE(differ, static_cast<int>(frames.size()) / 1000);
    const TrackingModeCounts& counts = tracking.counts();
    // Tracking mode must actually track: most frames are guided (a full search on each new placement,
    // every 20th frame, and on inconsistencies).
    EXPECT_LT(counts.full_searches, counts.frames / 2) << counts.full_searches << " of " << counts.frames;
    EXPECT_GT(tools_found, static_cast<int>(frames.size()));  // about two tools per frame
  }
}

// Two plates, one showing A and one showing B (the same markers: B is A turned over), in view together
// for 10 000 frames, moving at 1 m/s and turning at 180 deg/s (100 placements of 100 frames): no
// reported tool ever takes a detection of the other plate.
TEST_F(TrackingModeTest, AAndBNeverSwapIdentity) {
  const std::vector<ToolDefinition> plates = {PaperTool('A'), PaperTool('B')};
  MotionOptions motion;
  motion.frames = 10000;
  motion.frames_per_placement = 100;
  motion.loose_spheres = 2;
  motion.seed = 11;
  const std::vector<SyntheticFrame> frames = MakeMovingFrames(rig_, plates, motion);
  TrackingRecognizer tracking(rig_, plates);
  DefaultRecognizer full(rig_, plates);
  int swapped = 0, wrong = 0, wrong_full = 0, reported = 0;
  for (const SyntheticFrame& frame : frames) {
    for (const ToolMatch& match : full.Recognize(frame.left, frame.right).tools) wrong_full += !OwnedByTruth(match, frame);
    const FrameMatches got = tracking.Recognize(frame.left, frame.right);
    for (const ToolMatch& match : got.tools) {
      ++reported;
      wrong += !OwnedByTruth(match, frame);
      swapped += !tracking.last_was_full_search() && !OwnedByTruth(match, frame);
    }
  }
  // No guided frame takes another plate's (or marker's) detection; the full search's own mistakes
  // (a quarter-turned pose at grazing views, see APlateTurningOverIsAThenBNeverBoth) are not added to.
  EXPECT_LE(wrong, wrong_full);
  EXPECT_EQ(swapped, 0);
  EXPECT_GT(reported, 10000);  // both plates found in most frames
  EXPECT_LT(tracking.counts().full_searches, 3000) << "tracking mode hardly tracked";
}

// One plate turning over and over about its own y axis at 180 deg/s for 2000 frames: while A's side
// faces the rig it is A, else B (the scene holds whichever side faces). Temporal coherence never
// carries A onto B's side: no guided frame reports anything but the facing side's tool in its pose.
TEST_F(TrackingModeTest, APlateTurningOverIsAThenBNeverBoth) {
  const std::vector<ToolDefinition> plates = {PaperTool('A'), PaperTool('B')};
  TrackingRecognizer tracking(rig_, plates);
  DefaultRecognizer full(rig_, plates);
  std::mt19937 rng(3);
  SyntheticOptions options;
  options.noise_px = 0.02;
  int wrong = 0, wrong_guided = 0, wrong_full = 0, found = 0;
  for (int f = 0; f < 2000; ++f) {
    const double angle = M_PI * f / 210.0;  // 180 deg/s at 210 Hz
    Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
    turn.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Isometry3d a_pose = FacingPose(Eigen::Vector3d(30.0, -20.0, 1500.0)) * turn;
    const bool a_faces = (a_pose.linear() * Eigen::Vector3d::UnitZ()).z() < 0.0;
    SyntheticScene scene;
    scene.tracker_from_tool.assign(2, std::nullopt);
    scene.tracker_from_tool[a_faces ? 0 : 1] = a_faces ? a_pose : TurnedOver(a_pose);
    const SyntheticFrame frame = MakeSyntheticFrame(rig_, plates, scene, options, rng);
    for (const ToolMatch& match : full.Recognize(frame.left, frame.right).tools)
      wrong_full += match.tool != (a_faces ? 0 : 1) || !OwnedByTruth(match, frame);
    const FrameMatches got = tracking.Recognize(frame.left, frame.right);
    EXPECT_LE(got.tools.size(), 1u);
    for (const ToolMatch& match : got.tools) {
      ++found;
      const bool bad = match.tool != (a_faces ? 0 : 1) || !OwnedByTruth(match, frame);
      wrong += bad;
      wrong_guided += bad && !tracking.last_was_full_search();
    }
  }
  // Guided frames are never wrong. The full search itself reports a quarter-turned pose in some
  // grazing views (13 of the 2000 frames; the plate's far markers vanish without a trace, docs/
  // recognition.md, known limits); tracking mode, which searches fully there, adds none.
  EXPECT_EQ(wrong_guided, 0);
  EXPECT_LE(wrong, wrong_full);
  EXPECT_GT(found, 1000);
}

// A tool crossing the view at 1 m/s while A and B stand still: tracking mode reports it no later than
// the full-search period after the full search first does, and reports it nowhere the full search
// does not (leaving, it is dropped with the full search).
TEST_F(TrackingModeTest, AToolEnteringIsFoundWithinThePeriod) {
  MotionOptions motion;
  motion.loose_spheres = 4;
  motion.seed = 2;
  const std::vector<SyntheticFrame> frames = MakeCrossingFrames(rig_, tools_, 2, motion);
  TrackingModeOptions options;
  options.full_search_every = 20;
  TrackingRecognizer tracking(rig_, tools_, options);
  DefaultRecognizer full(rig_, tools_);
  int first_full = -1, first_tracking = -1, extra = 0;
  for (int f = 0; f < static_cast<int>(frames.size()); ++f) {
    const bool full_has = FindMatch(full.Recognize(frames[f].left, frames[f].right), 2) != nullptr;
    const FrameMatches got = tracking.Recognize(frames[f].left, frames[f].right);
    const ToolMatch* c = FindMatch(got, 2);
    if (full_has && first_full < 0) first_full = f;
    if (c && first_tracking < 0) first_tracking = f;
    if (c && !full_has) ++extra;
    if (c) {
      EXPECT_TRUE(OwnedByTruth(*c, frames[f])) << "frame " << f;
    }
  }
  ASSERT_GE(first_full, 0) << "the crossing tool was never in view";
  ASSERT_GE(first_tracking, 0);
  EXPECT_LT(first_tracking - first_full, options.full_search_every);
  EXPECT_EQ(extra, 0);
}

// B seen with three markers in both views and its other three each in one view only (merged with
// glints in the other), moving at 0.5 m/s: the full search finds it in its second pass (three in both
// views, made up with the one-view markers), and tracking mode verifies it as that pass accepts it,
// frame after frame, without falling back to a full search. The same frames without the one-view
// detections are below B's minimum of four: neither mode reports it.
TEST_F(TrackingModeTest, AToolCompletedByMarkersSeenInOneViewIsTrackedAsTheFullSearchFindsIt) {
  TrackingModeOptions options;
  options.full_search_every = 1000;
  for (const bool one_view_detections : {true, false}) {
    TrackingRecognizer tracking(rig_, tools_, options);
    DefaultRecognizer full(rig_, tools_);
    std::mt19937 rng(5);
    int reported = 0;
    for (int f = 0; f < 60; ++f) {
      SyntheticScene scene;
      Eigen::Isometry3d pose = FacingPose(Eigen::Vector3d(60.0, -20.0, 1500.0), -15.0, 20.0, -40.0);
      pose.pretranslate(Eigen::Vector3d(500.0, 0.0, 0.0) * (f / 210.0));
      scene.tracker_from_tool = {std::nullopt, pose, std::nullopt};
      SyntheticOptions synthetic;
      synthetic.noise_px = 0.02;
      SyntheticFrame frame = MakeSyntheticFrame(rig_, tools_, scene, synthetic, rng);
      MergeWithAGlint(1, 1, 0, &frame);
      MergeWithAGlint(0, 1, 2, &frame);
      MergeWithAGlint(1, 1, 5, &frame);
      if (!one_view_detections)
        for (int marker : {0, 2, 5}) MergeWithAGlint(marker == 2 ? 1 : 0, 1, marker, &frame);
      const FrameMatches expected = full.Recognize(frame.left, frame.right);
      const FrameMatches got = tracking.Recognize(frame.left, frame.right);
      EXPECT_TRUE(SameMatches(expected, got)) << "frame " << f;
      if (const ToolMatch* b = FindMatch(got, 1)) {
        ++reported;
        EXPECT_TRUE(OwnedByTruth(*b, frame)) << "frame " << f;
      }
    }
    if (one_view_detections) {
      EXPECT_EQ(reported, 60);
      EXPECT_EQ(tracking.counts().full_searches, 1) << "only the first frame is searched fully";
      EXPECT_EQ(tracking.counts().inconsistencies, 0);
    } else {
      EXPECT_EQ(reported, 0);
    }
  }
}

// A five-marker tool tracked at rest, then seen with only three markers in both views that lie within
// 1 mm of a line, its other two each in one view: the full search seeds from no such triple (the turn
// about the line is all but free), so tracking mode may not verify the tool from them either, however
// well the prediction fits.
TEST_F(TrackingModeTest, ThreeMarkersNearlyInALineDoNotCarryATrackedTool) {
  ToolDefinition tool;
  tool.name = "NearlyInALine";
  tool.markers = {{0, 0, 0}, {50, 0, 0}, {100, 2, 0}, {30, 60, 0}, {85, 70, 0}};
  tool.facing = Eigen::Vector3d::UnitZ();
  tool.min_visible_markers = 4;
  const std::vector<ToolDefinition> tools = {tool};
  TrackingRecognizer tracking(rig_, tools);
  DefaultRecognizer full(rig_, tools);
  std::mt19937 rng(9);
  SyntheticScene scene;
  scene.tracker_from_tool = {FacingPose(Eigen::Vector3d(60.0, 10.0, 1450.0), 10.0, -15.0, 20.0)};
  SyntheticOptions synthetic;
  synthetic.noise_px = 0.02;
  for (int f = 0; f < 5; ++f) {
    const SyntheticFrame frame = MakeSyntheticFrame(rig_, tools, scene, synthetic, rng);
    ASSERT_NE(FindMatch(tracking.Recognize(frame.left, frame.right), 0), nullptr) << "frame " << f;
  }
  SyntheticFrame frame = MakeSyntheticFrame(rig_, tools, scene, synthetic, rng);
  MergeWithAGlint(1, 0, 3, &frame);
  MergeWithAGlint(0, 0, 4, &frame);
  EXPECT_EQ(FindMatch(full.Recognize(frame.left, frame.right), 0), nullptr);
  EXPECT_EQ(FindMatch(tracking.Recognize(frame.left, frame.right), 0), nullptr);
}

// A prediction the frame does not bear out is dropped, not reported: the tool tracked at rest, then
// in its place C (five of A's six marker positions; A's A5 is elsewhere), B in A's pose (four of
// A's positions: the plate turned over about its y axis and moved back),
// or A 40 mm away (beyond the window). Each time the full search decides.
TEST_F(TrackingModeTest, AWrongHypothesisFromThePreviousFrameIsDropped) {
  const Eigen::Isometry3d pose = FacingPose(Eigen::Vector3d(-40.0, 30.0, 1400.0), 20.0, 10.0);
  Eigen::Isometry3d moved = pose;
  moved.translation() += Eigen::Vector3d(40.0, 0.0, 0.0);
  struct Case {
    int tool;
    Eigen::Isometry3d tracker_from_tool;
  };
  for (const Case& next : {Case{2, pose}, Case{1, pose}, Case{0, moved}}) {
    TrackingRecognizer tracking(rig_, tools_);
    std::mt19937 rng(9);
    SyntheticOptions options;
    options.noise_px = 0.02;
    for (int f = 0; f < 5; ++f) {
      SyntheticScene scene;
      scene.tracker_from_tool = {pose, std::nullopt, std::nullopt};
      const SyntheticFrame frame = MakeSyntheticFrame(rig_, tools_, scene, options, rng);
      const FrameMatches got = tracking.Recognize(frame.left, frame.right);
      ASSERT_EQ(got.tools.size(), 1u);
      EXPECT_EQ(got.tools[0].tool, 0);
    }
    EXPECT_FALSE(tracking.last_was_full_search());
    SyntheticScene scene;
    scene.tracker_from_tool = {std::nullopt, std::nullopt, std::nullopt};
    scene.tracker_from_tool[next.tool] = next.tracker_from_tool;
    const SyntheticFrame frame = MakeSyntheticFrame(rig_, tools_, scene, options, rng);
    const FrameMatches got = tracking.Recognize(frame.left, frame.right);
    EXPECT_TRUE(tracking.last_was_full_search()) << "case tool " << next.tool;
    EXPECT_FALSE(tracking.last_inconsistency().empty());
    ASSERT_EQ(got.tools.size(), 1u) << "case tool " << next.tool;
    EXPECT_EQ(got.tools[0].tool, next.tool);
    EXPECT_TRUE(OwnedByTruth(got.tools[0], frame));
  }
}

// A and C tracked, then C taken out of the scene (gone from view) for 10 frames, then back: while it is
// gone, tracking mode reports A as the full search does without searching fully (C is searched for
// among the detections A leaves and not found there); the frame C is back, it is reported as the full
// search reports it.
TEST_F(TrackingModeTest, AToolLeavingTheViewNeedsNoFullSearch) {
  const Eigen::Isometry3d a = FacingPose(Eigen::Vector3d(-120.0, 30.0, 1450.0), 20.0, 10.0);
  const Eigen::Isometry3d c = FacingPose(Eigen::Vector3d(160.0, -20.0, 1500.0), -10.0, 15.0, 30.0);
  TrackingModeOptions options;
  options.full_search_every = 1000;
  TrackingRecognizer tracking(rig_, tools_, options);
  DefaultRecognizer full(rig_, tools_);
  std::mt19937 rng(4);
  SyntheticOptions synthetic;
  synthetic.noise_px = 0.02;
  synthetic.glints_per_view = 2;
  for (int f = 0; f < 25; ++f) {
    const bool c_in_view = f < 5 || f >= 15;
    SyntheticScene scene;
    scene.tracker_from_tool = {a, std::nullopt, c_in_view ? std::optional<Eigen::Isometry3d>(c) : std::nullopt};
    scene.loose_spheres = {Eigen::Vector3d(20.0, 90.0, 1350.0), Eigen::Vector3d(-60.0, -110.0, 1600.0)};
    const SyntheticFrame frame = MakeSyntheticFrame(rig_, tools_, scene, synthetic, rng);
    const FrameMatches expected = full.Recognize(frame.left, frame.right);
    const FrameMatches got = tracking.Recognize(frame.left, frame.right);
    EXPECT_TRUE(SameMatches(expected, got)) << "frame " << f;
    ASSERT_EQ(got.tools.size(), c_in_view ? 2u : 1u) << "frame " << f;
    for (const ToolMatch& match : got.tools) EXPECT_TRUE(OwnedByTruth(match, frame)) << "frame " << f;
    if (f == 5) {
      EXPECT_FALSE(tracking.last_was_full_search()) << "a tool leaving is no inconsistency";
      EXPECT_EQ(tracking.counts().tools_lost, 1);
    }
  }
  // The first frame, and the frame C is back (among the unexplained detections: an inconsistency).
  EXPECT_EQ(tracking.counts().full_searches, 2);
  EXPECT_EQ(tracking.counts().reasons.count("a tool among the unexplained detections"), 1u);
}

// A tool moving 8 mm a frame (1.7 m/s at 210 Hz) that stops dead: the constant-velocity prediction is
// then a whole step ahead, beyond its window (3 mm plus half the step), and the tool is verified at its
// last pose instead. Then it moves off again: a step from rest lies beyond the 3 mm window of a tool
// at rest, and within the full window of its last pose.
TEST_F(TrackingModeTest, AToolThatStopsDeadIsVerifiedAtItsLastPoseWithoutAFullSearch) {
  const Eigen::Isometry3d c = FacingPose(Eigen::Vector3d(160.0, -20.0, 1500.0), -10.0, 15.0, 30.0);
  TrackingModeOptions options;
  options.full_search_every = 1000;
  TrackingRecognizer tracking(rig_, tools_, options);
  std::mt19937 rng(6);
  SyntheticOptions synthetic;
  synthetic.noise_px = 0.02;
  double x = -160.0;
  for (int f = 0; f < 18; ++f) {
    if (f < 6 || f >= 12) x += 8.0;  // moving, stopped for six frames, moving again
    const Eigen::Isometry3d a = FacingPose(Eigen::Vector3d(x, 30.0, 1450.0), 20.0, 10.0);
    SyntheticScene scene;
    scene.tracker_from_tool = {a, std::nullopt, c};
    const SyntheticFrame frame = MakeSyntheticFrame(rig_, tools_, scene, synthetic, rng);
    const FrameMatches got = tracking.Recognize(frame.left, frame.right);
    ASSERT_EQ(got.tools.size(), 2u) << "frame " << f;
    for (const ToolMatch& match : got.tools) EXPECT_TRUE(OwnedByTruth(match, frame)) << "frame " << f;
    if (f > 0) EXPECT_FALSE(tracking.last_was_full_search()) << "frame " << f << ": " << tracking.last_inconsistency();
  }
  EXPECT_EQ(tracking.counts().full_searches, 1);  // the first frame
  EXPECT_EQ(tracking.counts().inconsistencies, 0);
  EXPECT_EQ(tracking.counts().tools_lost, 0);
}

TEST_F(TrackingModeTest, RejectsAPeriodBelowOne) {
  TrackingModeOptions options;
  options.full_search_every = 0;
  EXPECT_THROW({ TrackingRecognizer recognizer(rig_, tools_, options); }, std::invalid_argument);
}

}  // namespace
}  // namespace nir
