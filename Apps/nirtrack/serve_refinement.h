// nirtrack serve --refine ask|auto|off (docs/calibration.md, "Refinement while serving"): once the rig
// check no longer trusts the rig, the tracked tools refine it (Calibration/live_rig_refinement.h). A
// refinement that passes its acceptance rules is written to a new rig file beside the old one (which
// is kept) and, with "auto", applied at once; with "ask" it is announced to every OpenIGTLink client
// (STATUS, error name RigRefinement) and applied on the ApplyRigRefinement command. Applied, the rig
// is checked again from scratch (UNCHECKED) before any tool is valid.
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "Calibration/live_rig_refinement.h"
#include "Streaming/openigtlink_server.h"
#include "Tracking/frame_processor.h"
#include "Tracking/rig_health.h"

namespace nirtrack {

class ServeRefinement {
 public:
  // old_rig_path: the rig file serve was started with ("" for a scene's or sequence's own rig: the new
  // file then goes to the current folder).
  ServeRefinement(std::string mode, std::string old_rig_path, const nir::StereoRig& rig,
                  const std::vector<nir::ToolDefinition>& tools, std::shared_ptr<nir::FrameProcessor> processor,
                  std::shared_ptr<nir::RigHealthMonitor> monitor);
  // Main thread, every turn of serve's loop.
  void Poll(nir::OpenIGTLinkServer& server);
  // The ApplyRigRefinement command (a client thread).
  nir::CommandResult ApplyCommand();
  int applied() const;

 private:
  std::string Apply(const nir::RigRefinementResult& result);  // the new file's path; mutex_ held

  const std::string mode_, old_rig_path_;
  std::shared_ptr<nir::FrameProcessor> processor_;
  std::shared_ptr<nir::RigHealthMonitor> monitor_;
  std::shared_ptr<nir::LiveRigRefiner> refiner_;
  mutable std::mutex mutex_;
  std::optional<nir::RigRefinementResult> proposed_;
  int applied_ = 0;
  int logged_attempts_ = 0;  // main thread
};

}  // namespace nirtrack
