// The rig-health benchmark of `nirtrack bench-rig-health` (docs/calibration.md): synthetic centres
// (synthetic_detections.h) projected through the true rig, whose right camera is moved by a bump
// (Simulation/rig_motion.h), tracked with the rig file as it was, at 60 Hz. Independent truth: the
// tools' poses and the moved camera.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "Simulation/rig_motion.h"

namespace nir {

struct BumpTrial {
  std::string what;          // e.g. "0.10 deg about y (vertical)"
  RightCameraMove move;
  int tools = 1;             // 1 (ToolA) or 3 (A, B, C)
  int bump_frame = 0;        // frames tracked before the bump (the rig checked and OK)
  int detected_frame = -1;   // frames from the bump until BUMPED; -1: not within the run
  int valid_after_bump = 0;  // valid poses from the bump until BUMPED
  int valid_over_1mm = 0;    // of those, tips more than 1 mm from the truth
  double max_valid_tip_error_mm = 0.0;
  bool ok_before_bump = false;
};

struct FalseAlarmRun {
  std::int64_t frames = 0;
  int bumped = 0;                    // entries into BUMPED (each re-armed with Recheck)
  std::int64_t degraded_frames = 0;
  std::int64_t held_back_frames = 0; // frames OK or DEGRADED whose tools the frame's own test held back
  std::int64_t valid_poses = 0;
  double max_statistic_sigma = 0.0;
};

// Every bump of the list about each axis of the right camera (rotations 0.02..0.5 deg,
// translations 0.2 and 1 mm), with one and with three tools; frames_after: how long to wait for BUMPED.
std::vector<BumpTrial> RunBumpTrials(int frames_after = 120, std::uint32_t seed = 1);
// Unbumped frames with a new random pose every frame (fast motion), each marker hidden with
// probability 0.1 (partial occlusion), two glints per view and one loose sphere.
FalseAlarmRun RunFalseAlarms(std::int64_t frames, std::uint32_t seed = 7);

}  // namespace nir
