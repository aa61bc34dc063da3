// serve --refine: serve_refinement.h.
#include "serve_refinement.h"

#include <spdlog/spdlog.h>

namespace nirtrack {
namespace {

void LogApplied(const std::string& path, const std::string& summary) {
  spdlog::warn("rig refined and applied, written to {} (the old rig file is kept): {}; checking it against the tools",
               path, summary);
}

}  // namespace

ServeRefinement::ServeRefinement(std::string mode, std::string old_rig_path, const nir::StereoRig& rig,
                                 const std::vector<nir::ToolDefinition>& tools,
                                 std::shared_ptr<nir::FrameProcessor> processor,
                                 std::shared_ptr<nir::RigHealthMonitor> monitor)
    : control_(nir::ParseRigRefinementMode(mode), std::move(old_rig_path), rig, tools, std::move(processor),
               std::move(monitor)) {}

void ServeRefinement::Poll(nir::OpenIGTLinkServer& server) {
  const nir::RigRefinementEvent event = control_.Poll();
  switch (event.kind) {
    case nir::RigRefinementEvent::Kind::kNone:
      return;
    case nir::RigRefinementEvent::Kind::kRefused:
      spdlog::info("rig refinement from the tools not proposed: {}", event.reason);
      return;
    case nir::RigRefinementEvent::Kind::kApplyFailed:
      spdlog::error("the refined rig could not be applied: {}", event.reason);
      return;
    case nir::RigRefinementEvent::Kind::kApplied:
      LogApplied(event.path, event.summary);
      server.BroadcastStatus(13, "rig refined and applied (" + event.path + "): " + event.summary, "RigRefinement");
      return;
    case nir::RigRefinementEvent::Kind::kProposed: {
      const std::string text = "rig refinement proposed: " + event.summary + "; send ApplyRigRefinement to use it";
      spdlog::warn("{}", text);
      server.BroadcastStatus(13, text, "RigRefinement");
      return;
    }
  }
}

nir::CommandResult ServeRefinement::ApplyCommand() {
  nir::CommandResult result;
  result.message = "Command failed. See error message.";
  if (!control_.enabled()) {
    result.error = "ApplyRigRefinement: refinement is off (--refine off or --rig-check off)";
    return result;
  }
  const nir::RigRefinementApplied applied = control_.Apply();
  if (!applied.applied) {
    result.error = "ApplyRigRefinement: " + applied.error;
    return result;
  }
  LogApplied(applied.path, applied.summary);
  result.success = true;
  result.message =
      "ApplyRigRefinement: the refined rig is applied and written to " + applied.path + "; " + applied.summary;
  return result;
}

}  // namespace nirtrack
