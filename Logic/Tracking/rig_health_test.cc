// Rig health on synthetic detections (Testing/synthetic_detections.h): centres projected through the
// true rig, which the scene's bump moves (Simulation/rig_motion.h), tracked with the rig file as it
// was. Truth: the tools' poses and the true right camera.
#include "Tracking/rig_health.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "Simulation/rig_motion.h"
#include "Testing/synthetic_detections.h"
#include "Tracking/frame_processor.h"

namespace nir {
namespace {

struct HealthRun {
  std::vector<RigHealthState> states;
  int valid_while_not_trusted = 0;  // valid poses while UNCHECKED or BUMPED
  int valid = 0;
  int valid_tip_over_1mm = 0;      // from the bump on
  int degraded_frames = 0;
  int held_back_by_scale = 0;      // tools made not visible for the scale bias of a DEGRADED rig
  double max_statistic = 0.0;
};

// Frames of `tools` at random places (a new place every frame: fast motion), projected through the
// rig with the right camera moved by `move` from frame `bump_frame` on; tracked with `file_rig`.
HealthRun RunHealth(const StereoRig& file_rig, const RightCameraMove& move, int bump_frame, int frames,
                    const std::vector<ToolDefinition>& tools, std::uint32_t seed, double noise_px = 0.05,
                    const RigHealthOptions& health_options = {}) {
  FrameProcessor processor(file_rig, tools);
  auto monitor = std::make_shared<RigHealthMonitor>(file_rig, tools, health_options);
  processor.SetRigHealthMonitor(monitor);
  StereoRig true_rig = file_rig;
  std::mt19937 rng(seed);
  SyntheticOptions options;
  options.noise_px = noise_px;
  HealthRun run;
  for (int i = 0; i < frames; ++i) {
    RigMotion motion;
    motion.bumps.push_back({0.0, move});
    true_rig.right_from_left =
        i >= bump_frame ? MovedRightFromLeft(motion, file_rig.right_from_left, 1.0) : file_rig.right_from_left;
    SyntheticScene scene;
    for (const ToolDefinition& tool : tools)
      scene.tracker_from_tool.push_back(RandomFacingPose(true_rig, tool, 1200, 1800, 35, rng));
    const SyntheticFrame synthetic = MakeSyntheticFrame(true_rig, tools, scene, options, rng);
    const ProcessedFrame processed = processor.ProcessDetections(synthetic.left, synthetic.right);
    const RigHealthSnapshot health = monitor->Snapshot();
    run.states.push_back(health.state);
    if (std::getenv("RIG_HEALTH_DEBUG") && i % 10 == 0) std::printf("%d %s\n", i, health.StatusText().c_str());
    EXPECT_EQ(processed.tracked.rig_health, ToString(health.state));
    run.max_statistic = std::max(run.max_statistic, health.statistic_sigma);
    run.degraded_frames += health.state == RigHealthState::kDegraded;
    for (std::size_t t = 0; t < tools.size(); ++t) {
      const ToolPose& pose = processed.tracked.tools[t];
      run.held_back_by_scale += pose.reason.find("rig DEGRADED: its scale error") != std::string::npos;
      if (!pose.visible) continue;
      ++run.valid;
      if (health.state == RigHealthState::kUnchecked || health.state == RigHealthState::kBumped)
        ++run.valid_while_not_trusted;
      const Eigen::Vector3d true_tip = *scene.tracker_from_tool[t] * *tools[t].tip;
      if (i >= bump_frame && pose.tip && (*pose.tip - true_tip).norm() > 1.0) {
        ++run.valid_tip_over_1mm;
        if (std::getenv("RIG_HEALTH_DEBUG"))
          std::printf("frame %d tip off %.2f mm, markers %d: %s\n", i, (*pose.tip - true_tip).norm(),
                      static_cast<int>(std::count_if(pose.markers.begin(), pose.markers.end(), [](const auto& m) { return m.has_value(); })),
                      health.StatusText().c_str());
      }
    }
  }
  return run;
}

std::vector<ToolDefinition> PaperTools() { return {PaperTool('A'), PaperTool('B'), PaperTool('C')}; }

int BumpedFrames(const HealthRun& run) {
  return static_cast<int>(std::count(run.states.begin(), run.states.end(), RigHealthState::kBumped));
}

TEST(RigHealth, AnUnbumpedRigIsCheckedThenOkAndItsToolsValid) {
  const HealthRun run = RunHealth(PaperRig(), {}, 1 << 30, 600, PaperTools(), 11);
  EXPECT_EQ(run.states.front(), RigHealthState::kUnchecked);
  EXPECT_EQ(run.valid_while_not_trusted, 0);
  int ok = 0;
  for (RigHealthState s : run.states) {
    EXPECT_NE(s, RigHealthState::kBumped);
    ok += s == RigHealthState::kOk;
  }
  EXPECT_GT(ok, 550);
  EXPECT_GT(run.valid, 400);
  EXPECT_LT(run.max_statistic, 6.0);
}

// A rig file that no longer matches the cameras from the start: never OK, never a valid pose.
TEST(RigHealth, ARigBumpedBeforeTheStartIsNeverOkAndNoToolIsValid) {
  struct Case {
    const char* what;
    RightCameraMove move;
  };
  std::vector<Case> cases = {{"0.05 deg about the vertical axis", {}}, {"0.1 deg about the optical axis", {}},
                             {"1 mm sideways", {}}, {"0.05 deg about the horizontal axis", {}}};
  cases[0].move.rotation_deg = {0, 0.05, 0};
  cases[1].move.rotation_deg = {0, 0, 0.1};
  cases[2].move.translation_mm = {1.0, 0, 0};
  cases[3].move.rotation_deg = {0.05, 0, 0};
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    const HealthRun run = RunHealth(PaperRig(), c.move, 0, 120, PaperTools(), 3);
    for (RigHealthState s : run.states) EXPECT_NE(s, RigHealthState::kOk) << c.what;
    EXPECT_EQ(run.valid, 0) << c.what;
    // About the horizontal axis every marker leaves its epipolar line and nothing is recognized: the
    // offset test finds it from the detections alone.
    EXPECT_EQ(run.states.back(), RigHealthState::kBumped) << c.what;
  }
}

// A turn about the baseline while tracking: every marker leaves its epipolar line, so no tool is found
// and the tool tests get nothing. The detections' offsets find it, at the offset the turn predicts: a
// turn t about the right camera's x axis shifts its image rows by about f t.
TEST(RigHealth, ATurnAboutTheBaselineIsFoundFromTheDetectionsAlone) {
  for (const double degrees : {0.1, 0.5}) {
    for (const std::vector<ToolDefinition>& tools : {std::vector<ToolDefinition>{PaperTool('A')}, PaperTools()}) {
      RightCameraMove pitch;
      pitch.rotation_deg = {degrees, 0, 0};
      const HealthRun run = RunHealth(PaperRig(), pitch, 100, 160, tools, 9);
      const std::string what = std::to_string(degrees) + " deg, " + std::to_string(tools.size()) + " tools";
      EXPECT_EQ(run.states[99], RigHealthState::kOk) << what;
      int first_bumped = -1;
      for (int i = 100; i < 160 && first_bumped < 0; ++i)
        if (run.states[i] == RigHealthState::kBumped) first_bumped = i;
      ASSERT_GE(first_bumped, 100) << what;
      EXPECT_LE(first_bumped, 100 + 30) << what;  // 0.5 s at 60 Hz
      for (int i = first_bumped; i < 160; ++i) EXPECT_EQ(run.states[i], RigHealthState::kBumped) << what << " " << i;
      EXPECT_EQ(run.valid_tip_over_1mm, 0) << what;
    }
  }
  // The offset itself, on a monitor fed directly: rows shifted by f t.
  const StereoRig file_rig = PaperRig();
  const std::vector<ToolDefinition> tools = PaperTools();
  RightCameraMove pitch;
  pitch.rotation_deg = {0.2, 0, 0};
  const StereoRig true_rig = MovedRig(file_rig, pitch);
  FrameProcessor processor(file_rig, tools);
  auto monitor = std::make_shared<RigHealthMonitor>(file_rig, tools);
  processor.SetRigHealthMonitor(monitor);
  std::mt19937 rng(4);
  for (int i = 0; i < 25; ++i) {  // a full window of frames without tools
    SyntheticScene scene;
    for (const ToolDefinition& tool : tools) scene.tracker_from_tool.push_back(RandomFacingPose(true_rig, tool, 1200, 1800, 35, rng));
    const SyntheticFrame synthetic = MakeSyntheticFrame(true_rig, tools, scene, {}, rng);
    processor.ProcessDetections(synthetic.left, synthetic.right);
  }
  const RigHealthSnapshot health = monitor->Snapshot();
  EXPECT_EQ(health.state, RigHealthState::kBumped);
  const double expected_px = file_rig.right.focal_px() * 0.2 * M_PI / 180.0;
  EXPECT_NEAR(std::abs(health.epipolar_offset_px), expected_px, 0.15 * expected_px) << health.StatusText();
  EXPECT_NE(health.reason.find("epipolar lines"), std::string::npos) << health.reason;
}

// Frames with loose spheres and glints only (no tool): the true pairs stay on their lines, so the
// offset test never fires, however the glints fall.
TEST(RigHealth, DetectionsWithoutToolsRaiseNoOffsetAlarm) {
  const StereoRig rig = PaperRig();
  const std::vector<ToolDefinition> tools = PaperTools();
  RigHealthMonitor monitor(rig, tools);
  std::mt19937 rng(17);
  SyntheticOptions options;
  options.glints_per_view = 4;
  std::uniform_real_distribution<double> lateral(-250.0, 250.0), depth(1200.0, 1800.0);
  int seen_in_both = 0;
  for (int i = 0; i < 3000; ++i) {
    SyntheticScene scene;
    scene.tracker_from_tool.assign(tools.size(), std::nullopt);
    const int loose = 1 + i % 3;  // 1 to 3 loose spheres, placed anew every 300 frames
    std::mt19937 placement(static_cast<std::uint32_t>(i / 300));
    for (int k = 0; k < loose; ++k) scene.loose_spheres.push_back({lateral(placement), lateral(placement), depth(placement)});
    const SyntheticFrame synthetic = MakeSyntheticFrame(rig, tools, scene, options, rng);
    TrackedFrame tracked;
    tracked.tools.resize(tools.size());
    monitor.Update({}, synthetic.left, synthetic.right, &tracked);
    ASSERT_NE(monitor.Snapshot().state, RigHealthState::kBumped) << i << ": " << monitor.Snapshot().StatusText();
    seen_in_both += !synthetic.left.markers.empty() && !synthetic.right.markers.empty();
  }
  EXPECT_GT(seen_in_both, 2900);  // the test had detections to pair
}

// The offset test by hand: 3 frames of 5 pairs at +2 px (pair noise 0.1 px, calibration 0.05 px) give
// offset 2, deviate 2 / sqrt(0.01 / 15 + 0.0025) = 35.5; the same with the true pairs still on the line,
// or with fewer pairs per frame than asked, is not gathered off the line.
TEST(RigHealth, OffsetTestByHand) {
  std::vector<double> off(15, 2.0);
  off[0] = 1.95, off[1] = 2.05;
  off.push_back(-17.0);  // a stray pair
  const EpipolarOffsetTest test = TestEpipolarOffsets(off, 3, 0.1, 0.05, 3);
  EXPECT_TRUE(test.gathered_off_line);
  EXPECT_EQ(test.pairs, 15);
  EXPECT_EQ(test.on_line, 0);
  EXPECT_NEAR(test.offset_px, 2.0, 1e-12);
  EXPECT_NEAR(test.sigma, 2.0 / std::sqrt(0.01 / 15 + 0.0025), 1e-6);
  std::vector<double> with_line = off;
  for (int k = 0; k < 4; ++k) with_line.push_back(0.01 * k);
  EXPECT_FALSE(TestEpipolarOffsets(with_line, 3, 0.1, 0.05, 3).gathered_off_line);
  EXPECT_FALSE(TestEpipolarOffsets(off, 6, 0.1, 0.05, 3).gathered_off_line);  // 15 pairs in 6 frames
}

// Bumped while tracking: BUMPED within a few frames, latched, and no tool valid from then on; no
// valid pose more than 1 mm off at the tip in between.
TEST(RigHealth, ABumpWhileTrackingIsCaughtAndLatched) {
  RightCameraMove yaw;
  yaw.rotation_deg = {0, 0.1, 0};
  const HealthRun run = RunHealth(PaperRig(), yaw, 100, 300, {PaperTool('A')}, 5);
  EXPECT_EQ(run.states[99], RigHealthState::kOk);
  int first_bumped = -1;
  for (int i = 100; i < 300; ++i)
    if (run.states[i] == RigHealthState::kBumped && first_bumped < 0) first_bumped = i;
  ASSERT_GE(first_bumped, 100);
  EXPECT_LE(first_bumped, 100 + 30);  // 0.5 s at 60 Hz
  for (int i = first_bumped; i < 300; ++i) EXPECT_EQ(run.states[i], RigHealthState::kBumped) << i;
  EXPECT_EQ(run.valid_while_not_trusted, 0);
  EXPECT_EQ(run.valid_tip_over_1mm, 0);
}

// A shift of 0.2 mm along the baseline scales every point by 0.2 mm over the baseline (about 600 ppm):
// beyond the calibration's allowance (DEGRADED) but not BUMPED. Its tools are then held back where that
// scale puts them more than 0.5 mm off, and far fewer wrong tips are valid than with the rule off.
TEST(RigHealth, ADegradedRigHoldsBackTheToolsItsScaleBiasPutsTooFarOff) {
  RightCameraMove shift;
  shift.translation_mm = {0.2, 0, 0};
  RigHealthOptions rule_off;
  rule_off.max_position_error_mm = 0.0;
  const HealthRun with_rule = RunHealth(PaperRig(), shift, 100, 300, PaperTools(), 8);
  const HealthRun without = RunHealth(PaperRig(), shift, 100, 300, PaperTools(), 8, 0.05, rule_off);
  std::printf("0.2 mm along x, three tools, 200 frames after the shift: DEGRADED in %d frames; held back by the scale %d; "
              "valid tips more than 1 mm off %d (rule off: %d, of %d valid)\n", with_rule.degraded_frames,
              with_rule.held_back_by_scale, with_rule.valid_tip_over_1mm, without.valid_tip_over_1mm, without.valid);
  EXPECT_EQ(BumpedFrames(with_rule), 0);
  EXPECT_GT(with_rule.degraded_frames, 100);
  EXPECT_GT(with_rule.held_back_by_scale, 100);
  EXPECT_EQ(without.held_back_by_scale, 0);
  EXPECT_LT(with_rule.valid_tip_over_1mm * 4, without.valid_tip_over_1mm);
  // Unbumped, the rule holds nothing back.
  const HealthRun still = RunHealth(PaperRig(), {}, 1 << 30, 600, PaperTools(), 11);
  EXPECT_EQ(still.held_back_by_scale, 0);
}

TEST(RigHealth, AcceptRecheckAndANewRigChangeTheState) {
  const StereoRig rig = PaperRig();
  const std::vector<ToolDefinition> tools = {PaperTool('A')};
  RigHealthMonitor monitor(rig, tools);
  EXPECT_EQ(monitor.Snapshot().state, RigHealthState::kUnchecked);
  const std::uint64_t generation = monitor.Snapshot().generation;
  monitor.Accept();
  EXPECT_TRUE(monitor.Snapshot().accepted);
  EXPECT_NE(monitor.Snapshot().generation, generation);
  monitor.Recheck("the right camera reconnected");
  EXPECT_EQ(monitor.Snapshot().state, RigHealthState::kUnchecked);
  EXPECT_FALSE(monitor.Snapshot().accepted);
  EXPECT_NE(monitor.Snapshot().StatusText().find("reconnected"), std::string::npos);
  TrackedFrame frame;
  frame.tools.resize(1);
  frame.tools[0].name = "ToolA";
  frame.tools[0].visible = true;
  monitor.Update({}, {}, {}, &frame);  // nothing in view: still unchecked, the tool not valid
  EXPECT_FALSE(frame.tools[0].visible);
  EXPECT_NE(frame.tools[0].reason.find("UNCHECKED"), std::string::npos) << frame.tools[0].reason;
}

// The user's AcceptRig (nirtrack serve's command, the module's button): refused while the rig is being
// checked or trusted; a BUMPED rig accepted makes its tools valid again, the statistic still reported.
TEST(RigHealth, OnlyABumpedRigIsAcceptedAndThenItsToolsAreValid) {
  const StereoRig file_rig = PaperRig();
  const std::vector<ToolDefinition> tools = {PaperTool('A')};
  FrameProcessor processor(file_rig, tools);
  auto monitor = std::make_shared<RigHealthMonitor>(file_rig, tools);
  processor.SetRigHealthMonitor(monitor);
  std::mt19937 rng(21);
  RigMotion yaw;
  yaw.bumps.push_back({0.0, {}});
  // 0.05 deg: most poses still pass their own gates (a larger turn fails them, accepted or not).
  yaw.bumps[0].move.rotation_deg = {0, 0.05, 0};
  StereoRig true_rig = file_rig;
  const auto run_frames = [&](int frames) {
    int valid = 0;
    for (int i = 0; i < frames; ++i) {
      SyntheticScene scene;
      scene.tracker_from_tool.push_back(RandomFacingPose(true_rig, tools[0], 1200, 1800, 35, rng));
      const SyntheticFrame synthetic = MakeSyntheticFrame(true_rig, tools, scene, {}, rng);
      valid += processor.ProcessDetections(synthetic.left, synthetic.right).tracked.tools[0].visible;
    }
    return valid;
  };
  const std::optional<std::string> unchecked = monitor->AcceptIfBumped();
  ASSERT_TRUE(unchecked.has_value());
  EXPECT_NE(unchecked->find("still being checked"), std::string::npos) << *unchecked;
  run_frames(60);
  ASSERT_EQ(monitor->Snapshot().state, RigHealthState::kOk);
  const std::optional<std::string> ok = monitor->AcceptIfBumped();
  ASSERT_TRUE(ok.has_value());
  EXPECT_NE(ok->find("nothing to accept"), std::string::npos) << *ok;
  EXPECT_FALSE(monitor->Snapshot().accepted);

  true_rig.right_from_left = MovedRightFromLeft(yaw, file_rig.right_from_left, 1.0);
  run_frames(40);
  ASSERT_EQ(monitor->Snapshot().state, RigHealthState::kBumped);
  EXPECT_EQ(run_frames(20), 0);
  EXPECT_EQ(monitor->AcceptIfBumped(), std::nullopt);
  const RigHealthSnapshot accepted = monitor->Snapshot();
  EXPECT_TRUE(accepted.accepted);
  EXPECT_NE(accepted.state, RigHealthState::kBumped);
  EXPECT_GT(run_frames(40), 5);  // where its own pose gates pass (13 of 40 here)
  EXPECT_GT(monitor->Snapshot().statistic_sigma, 3.29);  // still reported as it is
  const std::optional<std::string> again = monitor->AcceptIfBumped();
  ASSERT_TRUE(again.has_value());
  EXPECT_NE(again->find("already accepted"), std::string::npos) << *again;
}

TEST(RigHealth, ChiSquareDeviateMatchesKnownQuantiles) {
  // chi-square upper 0.1 % points: 1 dof 10.83, 10 dof 29.59, 100 dof 149.45 (z = 3.09).
  EXPECT_NEAR(ChiSquareAsNormalDeviate(29.59, 10), 3.09, 0.05);
  EXPECT_NEAR(ChiSquareAsNormalDeviate(149.45, 100), 3.09, 0.02);
  EXPECT_NEAR(ChiSquareAsNormalDeviate(100, 100), 0.0, 0.1);
}

}  // namespace
}  // namespace nir
