// serve --refine: serve_refinement.h.
#include "serve_refinement.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <ctime>
#include <filesystem>

namespace nirtrack {
namespace {

// <old stem>-refined-<UTC time>.yml beside the old file, or rig-refined-<UTC time>.yml here.
std::string NewRigPath(const std::string& old_rig_path) {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &utc);
  if (old_rig_path.empty()) return fmt::format("rig-refined-{}.yml", stamp);
  const std::filesystem::path old(old_rig_path);
  return (old.parent_path() / fmt::format("{}-refined-{}.yml", old.stem().string(), stamp)).string();
}

}  // namespace

ServeRefinement::ServeRefinement(std::string mode, std::string old_rig_path, const nir::StereoRig& rig,
                                 const std::vector<nir::ToolDefinition>& tools,
                                 std::shared_ptr<nir::FrameProcessor> processor,
                                 std::shared_ptr<nir::RigHealthMonitor> monitor)
    : mode_(std::move(mode)), old_rig_path_(std::move(old_rig_path)), processor_(std::move(processor)),
      monitor_(std::move(monitor)) {
  if (mode_ == "off" || !monitor_) return;
  refiner_ = std::make_shared<nir::LiveRigRefiner>(rig, tools);
  // The processing thread: every frame's matches and detections, collected while the rig is not trusted.
  processor_->SetProcessedFrameObserver([refiner = refiner_, monitor = monitor_](const nir::ProcessedFrame& frame) {
    const nir::RigHealthSnapshot health = monitor->Snapshot();
    const bool untrusted = !health.accepted && (health.state == nir::RigHealthState::kBumped ||
                                                health.state == nir::RigHealthState::kDegraded);
    refiner->Offer(frame.matches, frame.left, frame.right, untrusted);
  });
}

std::string ServeRefinement::Apply(const nir::RigRefinementResult& result) {
  const std::string path = NewRigPath(old_rig_path_);
  nir::SaveRig(result.rig, path);
  processor_->SetRig(result.rig);
  monitor_->SetRig(result.rig);
  refiner_->SetRig(result.rig);
  ++applied_;
  spdlog::warn("rig refined and applied, written to {} (the old rig file is kept): {}; checking it against the tools",
               path, result.Summary());
  return path;
}

void ServeRefinement::Poll(nir::OpenIGTLinkServer& server) {
  if (!refiner_) return;
  std::optional<nir::RigRefinementResult> proposal = refiner_->TakeProposal();
  if (!proposal) {
    // A refused window is said once, so that the log tells why nothing is proposed yet.
    const std::optional<nir::RigRefinementResult> last = refiner_->LastAttempt();
    if (last && !last->accepted && refiner_->attempts() != logged_attempts_) {
      logged_attempts_ = refiner_->attempts();
      spdlog::info("rig refinement from the tools not proposed: {}", last->reason);
    }
    return;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (mode_ == "auto") {
    try {
      const std::string path = Apply(*proposal);
      server.BroadcastStatus(13, "rig refined and applied (" + path + "): " + proposal->Summary(), "RigRefinement");
    } catch (const std::exception& e) {
      spdlog::error("the refined rig could not be applied: {}", e.what());
    }
    return;
  }
  proposed_ = std::move(proposal);
  const std::string text = "rig refinement proposed: " + proposed_->Summary() + "; send ApplyRigRefinement to use it";
  spdlog::warn("{}", text);
  server.BroadcastStatus(13, text, "RigRefinement");
}

nir::CommandResult ServeRefinement::ApplyCommand() {
  nir::CommandResult result;
  std::lock_guard<std::mutex> lock(mutex_);
  result.message = "Command failed. See error message.";
  if (!refiner_) {
    result.error = "ApplyRigRefinement: refinement is off (--refine off or --rig-check off)";
    return result;
  }
  if (!proposed_) {
    result.error = "ApplyRigRefinement: no refinement is proposed";
    return result;
  }
  try {
    const std::string path = Apply(*proposed_);
    result.success = true;
    result.message = "ApplyRigRefinement: the refined rig is applied and written to " + path + "; " +
                     proposed_->Summary();
    proposed_.reset();
  } catch (const std::exception& e) {
    result.error = std::string("ApplyRigRefinement: ") + e.what();
  }
  return result;
}

int ServeRefinement::applied() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return applied_;
}

}  // namespace nirtrack
