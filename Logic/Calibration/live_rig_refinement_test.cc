// Live rig refinement on synthetic detections (Testing/synthetic_detections.h): centres projected
// through the true rig, whose right camera was turned after the rig file was made, tracked with the
// file's rig and checked by the rig health monitor, as `nirtrack serve --refine` wires them. Truth:
// the true right camera.
#include "Calibration/live_rig_refinement.h"

#include <gtest/gtest.h>

#include <chrono>
#include <random>
#include <thread>

#include "Simulation/rig_motion.h"
#include "Testing/synthetic_detections.h"
#include "Tracking/frame_processor.h"
#include "Tracking/rig_health.h"

namespace nir {
namespace {

double AngleDeg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear() * b.linear().transpose()).angle() * 180.0 / M_PI;
}

struct Wired {
  FrameProcessor processor;
  std::shared_ptr<RigHealthMonitor> monitor;
  std::shared_ptr<LiveRigRefiner> refiner;
};

TEST(LiveRigRefinement, ABumpedRigIsRefinedWhileTrackingAndThenCheckedOk) {
  const StereoRig file_rig = PaperRig();
  const std::vector<ToolDefinition> tools = {PaperTool('A'), PaperTool('C')};
  RightCameraMove yaw;
  yaw.rotation_deg = {0, 0.05, 0};
  const StereoRig true_rig = MovedRig(file_rig, yaw);

  FrameProcessor processor(file_rig, tools);
  auto monitor = std::make_shared<RigHealthMonitor>(file_rig, tools);
  auto refiner = std::make_shared<LiveRigRefiner>(file_rig, tools);
  processor.SetRigHealthMonitor(monitor);
  processor.SetProcessedFrameObserver([&](const ProcessedFrame& frame) {
    const RigHealthState state = monitor->Snapshot().state;
    refiner->Offer(frame.matches, frame.left, frame.right,
                   state == RigHealthState::kBumped || state == RigHealthState::kDegraded);
  });
  std::mt19937 rng(8);
  int valid = 0;
  const auto run = [&](int frames) {
    valid = 0;
    for (int i = 0; i < frames; ++i) {
      SyntheticScene scene;
      for (const ToolDefinition& tool : tools)
        scene.tracker_from_tool.push_back(RandomFacingPose(true_rig, tool, 1200, 1800, 35, rng));
      const SyntheticFrame synthetic = MakeSyntheticFrame(true_rig, tools, scene, {}, rng);
      const ProcessedFrame processed = processor.ProcessDetections(synthetic.left, synthetic.right);
      for (const ToolPose& pose : processed.tracked.tools) valid += pose.visible;
    }
  };
  // Trusted (UNCHECKED, then BUMPED only after the check): nothing is refined before BUMPED.
  run(30);
  ASSERT_EQ(monitor->Snapshot().state, RigHealthState::kBumped);
  EXPECT_EQ(refiner->attempts(), 0);
  run(120);  // a full window, then an attempt on the worker thread
  EXPECT_GE(refiner->attempts(), 1);
  std::optional<RigRefinementResult> proposal;
  for (int wait = 0; wait < 200 && !proposal; ++wait) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    proposal = refiner->TakeProposal();
  }
  ASSERT_TRUE(proposal.has_value()) << (refiner->LastAttempt() ? refiner->LastAttempt()->reason : "no attempt finished");
  const double before = AngleDeg(file_rig.right_from_left, true_rig.right_from_left);
  const double after = AngleDeg(proposal->rig.right_from_left, true_rig.right_from_left);
  EXPECT_NEAR(before, 0.05, 1e-6);
  EXPECT_LT(after, 0.005) << proposal->Summary();
  EXPECT_FALSE(refiner->TakeProposal().has_value());  // taken once

  // Applied as serve does: the processor, the monitor and the refiner get the new rig; the check
  // starts again and finds it OK; the tools are valid again.
  processor.SetRig(proposal->rig);
  monitor->SetRig(proposal->rig);
  refiner->SetRig(proposal->rig);
  EXPECT_EQ(monitor->Snapshot().state, RigHealthState::kUnchecked);
  run(60);
  EXPECT_EQ(monitor->Snapshot().state, RigHealthState::kOk) << monitor->Snapshot().StatusText();
  EXPECT_GT(valid, 15);  // of 80 tool poses after the check (random poses: many face away or are gated)
  EXPECT_EQ(refiner->attempts(), 1);  // a trusted rig is not refined again
}

TEST(LiveRigRefinement, ATrustedRigCollectsNothingAndTheProcessorRefusesOtherCameras) {
  const StereoRig rig = PaperRig();
  const std::vector<ToolDefinition> tools = {PaperTool('A')};
  LiveRigRefinementOptions options;
  options.window_frames = 5;
  options.attempt_every = 1;
  LiveRigRefiner refiner(rig, tools, options);
  FrameProcessor processor(rig, tools);
  std::mt19937 rng(9);
  for (int i = 0; i < 20; ++i) {
    SyntheticScene scene;
    scene.tracker_from_tool.push_back(RandomFacingPose(rig, tools[0], 1200, 1800, 35, rng));
    const SyntheticFrame synthetic = MakeSyntheticFrame(rig, tools, scene, {}, rng);
    const ProcessedFrame processed = processor.ProcessDetections(synthetic.left, synthetic.right);
    refiner.Offer(processed.matches, synthetic.left, synthetic.right, false);
  }
  EXPECT_EQ(refiner.attempts(), 0);
  EXPECT_FALSE(refiner.TakeProposal().has_value());
  StereoRig other = rig;
  Eigen::Matrix3d k = rig.right.camera_matrix();
  k(0, 0) *= 1.001;
  other.right = CameraModel(k, rig.right.distortion(), rig.right.width(), rig.right.height());
  EXPECT_THROW(processor.SetRig(other), std::invalid_argument);
  StereoRig moved = rig;
  moved.right_from_left.translation().x() += 0.5;
  EXPECT_NO_THROW(processor.SetRig(moved));
}

}  // namespace
}  // namespace nir
