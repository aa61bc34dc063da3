// Refinement while tracking: rig_refinement_control.h.
#include "Tracking/rig_refinement_control.h"

#include <fmt/format.h>

#include <chrono>
#include <ctime>
#include <exception>
#include <filesystem>
#include <stdexcept>

#include "Calibration/live_rig_refinement.h"
#include "Tracking/frame_processor.h"
#include "Tracking/rig_health.h"

namespace nir {

RigRefinementMode ParseRigRefinementMode(const std::string& mode) {
  if (mode == "ask") return RigRefinementMode::kAsk;
  if (mode == "auto") return RigRefinementMode::kAuto;
  if (mode == "off") return RigRefinementMode::kOff;
  throw std::invalid_argument(fmt::format("rig refinement mode '{}': expected ask, auto or off", mode));
}

const char* ToString(RigRefinementMode mode) {
  switch (mode) {
    case RigRefinementMode::kAsk: return "ask";
    case RigRefinementMode::kAuto: return "auto";
    case RigRefinementMode::kOff: return "off";
  }
  return "off";
}

const char* ToString(RigRefinementState state) {
  switch (state) {
    case RigRefinementState::kNone: return "";
    case RigRefinementState::kProposed: return "PROPOSED";
    case RigRefinementState::kApplied: return "APPLIED";
  }
  return "";
}

std::string RefinedRigPath(const std::string& old_rig_path) {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &utc);
  if (old_rig_path.empty()) return fmt::format("rig-refined-{}.yml", stamp);
  const std::filesystem::path old(old_rig_path);
  return (old.parent_path() / fmt::format("{}-refined-{}.yml", old.stem().string(), stamp)).string();
}

RigRefinementControl::RigRefinementControl(RigRefinementMode mode, std::string old_rig_path, const StereoRig& rig,
                                           const std::vector<ToolDefinition>& tools,
                                           std::shared_ptr<FrameProcessor> processor,
                                           std::shared_ptr<RigHealthMonitor> monitor)
    : mode_(mode), old_rig_path_(std::move(old_rig_path)), processor_(std::move(processor)),
      monitor_(std::move(monitor)) {
  if (mode_ == RigRefinementMode::kOff || !monitor_ || !processor_) return;
  refiner_ = std::make_shared<LiveRigRefiner>(rig, tools);
  // The processing thread: every frame's matches and detections, collected while the rig is not
  // trusted (an accepted rig is the user's choice: not refined behind their back).
  processor_->SetProcessedFrameObserver([refiner = refiner_, monitor = monitor_](const ProcessedFrame& frame) {
    const RigHealthSnapshot health = monitor->Snapshot();
    const bool untrusted = !health.accepted && (health.state == RigHealthState::kBumped ||
                                                health.state == RigHealthState::kDegraded);
    refiner->Offer(frame.matches, frame.left, frame.right, untrusted);
  });
}

// The processor's observer keeps the refiner and the monitor alive for as long as it may be called.
RigRefinementControl::~RigRefinementControl() = default;

std::string RigRefinementControl::ApplyLocked(const RigRefinementResult& result) {
  const std::string path = RefinedRigPath(old_rig_path_);
  SaveRig(result.rig, path);  // first: nothing changes when the file cannot be written
  processor_->SetRig(result.rig);
  monitor_->SetRig(result.rig);
  refiner_->SetRig(result.rig);
  ++applied_;
  state_ = RigRefinementState::kApplied;
  return path;
}

RigRefinementEvent RigRefinementControl::Poll() {
  RigRefinementEvent event;
  if (!refiner_) return event;
  std::optional<RigRefinementResult> proposal = refiner_->TakeProposal();
  if (!proposal) {
    // A refused window is reported once, so that the front end can say why nothing is proposed yet.
    const std::optional<RigRefinementResult> last = refiner_->LastAttempt();
    if (last && !last->accepted && refiner_->attempts() != reported_attempts_) {
      reported_attempts_ = refiner_->attempts();
      event.kind = RigRefinementEvent::Kind::kRefused;
      event.reason = last->reason;
    }
    return event;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  event.summary = proposal->Summary();
  if (mode_ == RigRefinementMode::kAuto) {
    try {
      event.path = ApplyLocked(*proposal);
      event.kind = RigRefinementEvent::Kind::kApplied;
    } catch (const std::exception& e) {
      event.kind = RigRefinementEvent::Kind::kApplyFailed;
      event.reason = e.what();
    }
    return event;
  }
  proposed_ = std::make_unique<RigRefinementResult>(std::move(*proposal));
  state_ = RigRefinementState::kProposed;
  event.kind = RigRefinementEvent::Kind::kProposed;
  return event;
}

RigRefinementApplied RigRefinementControl::Apply() {
  RigRefinementApplied out;
  std::lock_guard<std::mutex> lock(mutex_);
  if (!refiner_) {
    out.error = "refinement is off";
    return out;
  }
  if (!proposed_) {
    out.error = "no refinement is proposed";
    return out;
  }
  try {
    out.path = ApplyLocked(*proposed_);
    out.summary = proposed_->Summary();
    out.applied = true;
    proposed_.reset();
  } catch (const std::exception& e) {
    out.error = e.what();  // the proposal stays: the user may free the folder and try again
  }
  return out;
}

std::string RigRefinementControl::Proposal() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return proposed_ ? proposed_->Summary() : std::string();
}

RigRefinementState RigRefinementControl::state() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return state_;
}

int RigRefinementControl::applied() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return applied_;
}

}  // namespace nir
