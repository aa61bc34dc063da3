// Refinement of the rig while the tracker runs (`nirtrack serve --refine`; docs/calibration.md,
// "Refinement while serving"): once the rig check has found the rig worse than its file explains,
// the tools' sightings of the latest frames are kept in a sliding window, and a bundle adjustment
// (rig_refinement.h, the same acceptance rules as `calibrate --refine`) runs on a worker thread
// whenever enough new frames came in. An accepted refinement is handed to the caller as a proposal;
// the caller applies it (or asks the user first). As OptiTrack Motive's continuous calibration, never
// from too little data: a refused window proposes nothing.
#pragma once

#include <future>
#include <mutex>
#include <optional>
#include <deque>
#include <vector>

#include "Calibration/rig_refinement.h"

namespace nir {

struct LiveRigRefinementOptions {
  int window_frames = 90;       // frames with sightings in the sliding window
  int attempt_every = 30;       // new frames with sightings between two attempts
  RigRefinementOptions refinement;
};

// Thread-safe: Offer from the processing thread, the rest from anywhere.
class LiveRigRefiner {
 public:
  LiveRigRefiner(StereoRig rig, std::vector<ToolDefinition> tools, LiveRigRefinementOptions options = {});
  ~LiveRigRefiner();  // waits for a running attempt

  // One processed frame. collect: the rig check does not trust the rig as it is (DEGRADED or BUMPED);
  // false empties the window (a trusted rig needs no refinement, and old frames would mislead).
  void Offer(const FrameMatches& matches, const ViewDetections& left, const ViewDetections& right, bool collect);
  // The last accepted refinement not yet taken (nullopt when none), and the last attempt's outcome.
  std::optional<RigRefinementResult> TakeProposal();
  std::optional<RigRefinementResult> LastAttempt() const;
  int attempts() const;
  // The rig now in use (after a refinement was applied): the window restarts.
  void SetRig(StereoRig rig);

 private:
  void CollectFinishedAttempt();  // with mutex_ held

  mutable std::mutex mutex_;
  StereoRig rig_;
  const std::vector<ToolDefinition> tools_;
  const LiveRigRefinementOptions options_;
  std::deque<RefinementFrame> window_;
  int since_attempt_ = 0;
  int attempts_ = 0;
  std::future<RigRefinementResult> running_;
  std::optional<RigRefinementResult> proposal_, last_;
};

}  // namespace nir
