// Rig-health benchmark (rig_health_benchmark.h): the monitor of Tracking/rig_health.h in the frame
// processor, fed synthetic detections of a moved rig.
#include "Testing/rig_health_benchmark.h"

#include <fmt/format.h>

#include <memory>
#include <random>

#include "Testing/synthetic_detections.h"
#include "Tracking/frame_processor.h"
#include "Tracking/rig_health.h"

namespace nir {
namespace {

std::vector<ToolDefinition> BenchTools(int count) {
  std::vector<ToolDefinition> tools = {PaperTool('A')};
  if (count >= 3) {
    tools.push_back(PaperTool('B'));
    tools.push_back(PaperTool('C'));
  }
  return tools;
}

void RunOneBump(BumpTrial& trial, int frames_after, std::uint32_t seed) {
  const StereoRig file_rig = PaperRig();
  const std::vector<ToolDefinition> tools = BenchTools(trial.tools);
  FrameProcessor processor(file_rig, tools);
  auto monitor = std::make_shared<RigHealthMonitor>(file_rig, tools);
  processor.SetRigHealthMonitor(monitor);
  StereoRig true_rig = file_rig;
  const Eigen::Isometry3d moved = MovedRig(file_rig, trial.move).right_from_left;
  std::mt19937 rng(seed);
  SyntheticOptions options;
  trial.bump_frame = 120;  // 2 s at 60 Hz: checked and OK before the bump
  for (int i = 0; i < trial.bump_frame + frames_after; ++i) {
    const bool bumped = i >= trial.bump_frame;
    true_rig.right_from_left = bumped ? moved : file_rig.right_from_left;
    SyntheticScene scene;
    for (const ToolDefinition& tool : tools) scene.tracker_from_tool.push_back(RandomFacingPose(true_rig, tool, 1200, 1800, 35, rng));
    const SyntheticFrame synthetic = MakeSyntheticFrame(true_rig, tools, scene, options, rng);
    const ProcessedFrame processed = processor.ProcessDetections(synthetic.left, synthetic.right);
    const RigHealthSnapshot health = monitor->Snapshot();
    if (i == trial.bump_frame - 1) trial.ok_before_bump = health.state == RigHealthState::kOk;
    if (!bumped) continue;
    if (health.state == RigHealthState::kBumped) {
      trial.detected_frame = i - trial.bump_frame;
      return;
    }
    for (std::size_t t = 0; t < tools.size(); ++t) {
      const ToolPose& pose = processed.tracked.tools[t];
      if (!pose.visible || !pose.tip) continue;
      ++trial.valid_after_bump;
      const double error = (*pose.tip - *scene.tracker_from_tool[t] * *tools[t].tip).norm();
      trial.max_valid_tip_error_mm = std::max(trial.max_valid_tip_error_mm, error);
      trial.valid_over_1mm += error > 1.0;
    }
  }
}

}  // namespace

std::vector<BumpTrial> RunBumpTrials(int frames_after, std::uint32_t seed) {
  const char* axis_names[3] = {"x (horizontal)", "y (vertical)", "z (optical)"};
  std::vector<BumpTrial> trials;
  for (int tools : {1, 3})
    for (int axis = 0; axis < 3; ++axis) {
      for (double degrees : {0.02, 0.05, 0.1, 0.2, 0.5}) {
        BumpTrial trial;
        trial.tools = tools;
        trial.move.rotation_deg[axis] = degrees;
        trial.what = fmt::format("{:.2f} deg about {}", degrees, axis_names[axis]);
        trials.push_back(trial);
      }
      for (double mm : {0.2, 1.0}) {
        BumpTrial trial;
        trial.tools = tools;
        trial.move.translation_mm[axis] = mm;
        trial.what = fmt::format("{:.1f} mm along {}", mm, axis_names[axis]);
        trials.push_back(trial);
      }
    }
  std::uint32_t trial_seed = seed;
  for (BumpTrial& trial : trials) RunOneBump(trial, frames_after, trial_seed++);
  return trials;
}

FalseAlarmRun RunFalseAlarms(std::int64_t frames, std::uint32_t seed) {
  const StereoRig rig = PaperRig();
  const std::vector<ToolDefinition> tools = BenchTools(3);
  FrameProcessor processor(rig, tools);
  auto monitor = std::make_shared<RigHealthMonitor>(rig, tools);
  processor.SetRigHealthMonitor(monitor);
  std::mt19937 rng(seed);
  std::bernoulli_distribution hide(0.1);
  SyntheticOptions options;
  options.glints_per_view = 2;
  FalseAlarmRun run;
  run.frames = frames;
  for (std::int64_t i = 0; i < frames; ++i) {
    SyntheticScene scene;
    for (std::size_t t = 0; t < tools.size(); ++t) {
      scene.tracker_from_tool.push_back(RandomFacingPose(rig, tools[t], 1200, 1800, 35, rng));
      for (std::size_t m = 0; m < tools[t].markers.size(); ++m)
        if (hide(rng)) scene.hidden.emplace_back(static_cast<int>(t), static_cast<int>(m));
    }
    std::uniform_real_distribution<double> spread(-200.0, 200.0);
    scene.loose_spheres.push_back(Eigen::Vector3d(215 + spread(rng), spread(rng), 1500 + spread(rng)));
    const SyntheticFrame synthetic = MakeSyntheticFrame(rig, tools, scene, options, rng);
    const ProcessedFrame processed = processor.ProcessDetections(synthetic.left, synthetic.right);
    const RigHealthSnapshot health = monitor->Snapshot();
    run.max_statistic_sigma = std::max(run.max_statistic_sigma, health.statistic_sigma);
    if (health.state == RigHealthState::kBumped) {
      ++run.bumped;
      monitor->Recheck("re-armed by the benchmark");
      continue;
    }
    run.degraded_frames += health.state == RigHealthState::kDegraded;
    bool held_back = false;
    for (const ToolPose& pose : processed.tracked.tools) {
      run.valid_poses += pose.visible;
      held_back = held_back || (!pose.reason.empty() && health.state != RigHealthState::kUnchecked);
    }
    run.held_back_frames += held_back;
  }
  return run;
}

}  // namespace nir
