// Live rig refinement: live_rig_refinement.h.
#include "Calibration/live_rig_refinement.h"

#include <chrono>

namespace nir {

LiveRigRefiner::LiveRigRefiner(StereoRig rig, std::vector<ToolDefinition> tools, LiveRigRefinementOptions options)
    : rig_(std::move(rig)), tools_(std::move(tools)), options_(options) {}

LiveRigRefiner::~LiveRigRefiner() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (running_.valid()) running_.wait();
}

void LiveRigRefiner::CollectFinishedAttempt() {
  if (!running_.valid() || running_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
  RigRefinementResult result = running_.get();
  last_ = result;
  if (result.accepted) proposal_ = std::move(result);
}

void LiveRigRefiner::Offer(const FrameMatches& matches, const ViewDetections& left, const ViewDetections& right,
                           bool collect) {
  std::lock_guard<std::mutex> lock(mutex_);
  CollectFinishedAttempt();
  if (!collect) {
    window_.clear();
    since_attempt_ = 0;
    return;
  }
  RefinementFrame frame = CollectSightings(tools_, matches, left, right, options_.refinement.default_sigma_px);
  if (frame.sightings.empty()) return;
  window_.push_back(std::move(frame));
  while (static_cast<int>(window_.size()) > options_.window_frames) window_.pop_front();
  ++since_attempt_;
  if (running_.valid() || static_cast<int>(window_.size()) < options_.window_frames ||
      since_attempt_ < options_.attempt_every)
    return;
  since_attempt_ = 0;
  ++attempts_;
  // The worker gets copies: the window moves on while it solves.
  running_ = std::async(std::launch::async, [rig = rig_, tools = tools_, frames = std::vector<RefinementFrame>(
                                                  window_.begin(), window_.end()),
                                              options = options_.refinement] {
    return RefineRig(rig, tools, frames, options);
  });
}

std::optional<RigRefinementResult> LiveRigRefiner::TakeProposal() {
  std::lock_guard<std::mutex> lock(mutex_);
  CollectFinishedAttempt();
  std::optional<RigRefinementResult> taken;
  taken.swap(proposal_);
  return taken;
}

std::optional<RigRefinementResult> LiveRigRefiner::LastAttempt() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_;
}

int LiveRigRefiner::attempts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return attempts_;
}

void LiveRigRefiner::SetRig(StereoRig rig) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (running_.valid()) running_.wait();  // its result is for the old rig: dropped
  running_ = {};
  rig_ = std::move(rig);
  window_.clear();
  since_attempt_ = 0;
  proposal_.reset();
}

}  // namespace nir
