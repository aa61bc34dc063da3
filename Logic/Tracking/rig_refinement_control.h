// Refinement of a bumped rig while tracking, as every front end runs it (`nirtrack serve --refine` and
// the Slicer module's Refine setting; docs/calibration.md, "Refinement while serving"): once the rig
// check no longer trusts the rig (DEGRADED or BUMPED), the tracked tools' sightings feed a live bundle
// adjustment (Calibration/live_rig_refinement.h). A refinement that passes its acceptance rules is
//   - "ask":  held as a proposal until Apply() (the user's word);
//   - "auto": applied at once by Poll();
//   - "off":  never made.
// Applying writes the new rig to a new file beside the old one (the old file is kept, untouched) and
// gives the rig to the processor, the rig check and the refiner: the check starts again from
// UNCHECKED, so that no tool is valid with the new rig before it has been checked.
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"

namespace nir {

class FrameProcessor;
class LiveRigRefiner;
class RigHealthMonitor;
struct RigRefinementResult;

enum class RigRefinementMode { kAsk, kAuto, kOff };
// "ask", "auto" or "off"; anything else: std::invalid_argument naming the value and the choices.
RigRefinementMode ParseRigRefinementMode(const std::string& mode);
const char* ToString(RigRefinementMode mode);

// What a refinement has come to: nothing yet, a proposal waiting for Apply(), or a rig applied (until
// the next proposal).
enum class RigRefinementState { kNone, kProposed, kApplied };
const char* ToString(RigRefinementState state);  // "", "PROPOSED", "APPLIED"

// One Poll()'s news.
struct RigRefinementEvent {
  enum class Kind {
    kNone,
    kProposed,      // "ask": summary is the proposal's expected effect
    kApplied,       // "auto": applied, written to path
    kApplyFailed,   // "auto": the refinement could not be applied (reason: the error)
    kRefused,       // an attempt refused by the acceptance rules (reason), once per attempt
  };
  Kind kind = Kind::kNone;
  std::string summary;  // RigRefinementResult::Summary() of the proposal or applied refinement
  std::string path;     // kApplied: the new rig file
  std::string reason;   // kRefused, kApplyFailed
};

struct RigRefinementApplied {
  bool applied = false;
  std::string path;     // the new rig file
  std::string summary;  // the applied refinement's expected effect
  std::string error;    // why not: "refinement is off", "no refinement is proposed", or the failure
};

// <old stem>-refined-<UTC time>.yml beside old_rig_path, or rig-refined-<UTC time>.yml in the current
// folder when old_rig_path is empty (the rig came with a scene or sequence, not from a file).
std::string RefinedRigPath(const std::string& old_rig_path);

// Thread-safe: Poll() from one thread (the front end's main loop), Apply() and the rest from any.
class RigRefinementControl {
 public:
  // Off (nothing collected, enabled() false) when mode is kOff or monitor is null (no rig check).
  // Otherwise observes every processed frame of `processor` (SetProcessedFrameObserver: call before
  // processing starts). old_rig_path: the rig file in use ("" when the rig has no file of its own).
  RigRefinementControl(RigRefinementMode mode, std::string old_rig_path, const StereoRig& rig,
                       const std::vector<ToolDefinition>& tools, std::shared_ptr<FrameProcessor> processor,
                       std::shared_ptr<RigHealthMonitor> monitor);
  ~RigRefinementControl();
  RigRefinementControl(const RigRefinementControl&) = delete;
  RigRefinementControl& operator=(const RigRefinementControl&) = delete;

  bool enabled() const { return refiner_ != nullptr; }
  RigRefinementMode mode() const { return mode_; }
  // The news since the last call; "auto" applies a new refinement here.
  RigRefinementEvent Poll();
  // Applies the pending proposal.
  RigRefinementApplied Apply();
  // The pending proposal's expected effect; empty when none.
  std::string Proposal() const;
  RigRefinementState state() const;
  int applied() const;  // refinements applied

 private:
  std::string ApplyLocked(const RigRefinementResult& result);  // the new file's path; mutex_ held

  const RigRefinementMode mode_;
  const std::string old_rig_path_;  // every new file is named after it
  std::shared_ptr<FrameProcessor> processor_;
  std::shared_ptr<RigHealthMonitor> monitor_;
  std::shared_ptr<LiveRigRefiner> refiner_;
  mutable std::mutex mutex_;
  std::unique_ptr<RigRefinementResult> proposed_;
  RigRefinementState state_ = RigRefinementState::kNone;
  int applied_ = 0;
  int reported_attempts_ = 0;  // Poll()'s thread
};

}  // namespace nir
