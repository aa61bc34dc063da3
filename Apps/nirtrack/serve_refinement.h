// nirtrack serve --refine ask|auto|off (docs/calibration.md, "Refinement while serving"): the rig
// refinement of Tracking/rig_refinement_control.h, told to OpenIGTLink clients. A proposal ("ask") is
// announced to every client (STATUS, error name RigRefinement) and applied on the ApplyRigRefinement
// command; "auto" announces the rig it applied.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "Streaming/openigtlink_server.h"
#include "Tracking/frame_processor.h"
#include "Tracking/rig_health.h"
#include "Tracking/rig_refinement_control.h"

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

 private:
  nir::RigRefinementControl control_;
};

}  // namespace nirtrack
