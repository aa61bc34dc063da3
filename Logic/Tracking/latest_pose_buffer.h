// The newest pose of every tool, handed from the tracking pipeline's thread to a GUI thread (the
// Slicer module's timer, the Qt widgets). The producer never waits on the consumer; the consumer
// reads a consistent snapshot whenever it likes. A pose is only "valid" while it is both visible and
// fresh: when the pipeline stalls or its camera is lost, the consumer sees the tools go invalid
// instead of a frozen pose that looks tracked.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "Geometry/tool_pose.h"

namespace nir {

struct ToolPoseStatus {
  ToolPose pose;                  // the last one reported (visible or not); name always set
  bool valid = false;             // visible and at most stale_after old
  double age_s = -1.0;            // since the last report; < 0 before the first
  double visible_rate_hz = 0.0;   // visible poses per second over the rate window
  std::uint64_t reports = 0;      // frames that reported this tool
  std::uint64_t visible_reports = 0;
  std::uint64_t last_visible_sequence = 0;  // Put() count when last seen visible; 0 never
};

struct PoseSnapshot {
  std::uint64_t sequence = 0;     // number of Put() calls so far: unchanged means nothing new
  std::string frame;              // the newest frame's name and source timestamp
  double timestamp = 0.0;
  std::vector<ToolPoseStatus> tools;  // configuration order
  std::optional<std::string> error;   // why the producer stopped, if it did

  const ToolPoseStatus* Find(const std::string& name) const {
    for (const auto& tool : tools)
      if (tool.pose.name == name) return &tool;
    return nullptr;
  }
};

class LatestPoseBuffer {
 public:
  using Clock = std::chrono::steady_clock;

  // tool_names fixes the order of PoseSnapshot::tools; tools a frame reports that are not listed are
  // appended in first-seen order.
  explicit LatestPoseBuffer(std::vector<std::string> tool_names = {}, double stale_after_s = 0.25,
                            double rate_window_s = 1.0)
      : stale_after_s_(stale_after_s), rate_window_s_(rate_window_s) {
    for (auto& name : tool_names) Slot(name);
  }

  // Forgets every pose and the error and starts over with these tools (a new tracking session);
  // consumers keep their pointer to the buffer.
  void Reset(std::vector<std::string> tool_names) {
    std::lock_guard<std::mutex> lock(mutex_);
    entries_.clear();
    error_.reset();
    sequence_ = 0;
    frame_.clear();
    timestamp_ = 0.0;
    for (auto& name : tool_names) Slot(name);
  }

  // Producer side (pipeline thread): records every tool of the frame.
  void Put(const TrackedFrame& frame, Clock::time_point now = Clock::now()) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++sequence_;
    frame_ = frame.frame;
    timestamp_ = frame.timestamp;
    for (const ToolPose& pose : frame.tools) {
      Entry& entry = Slot(pose.name);
      entry.pose = pose;
      entry.last_report = now;
      ++entry.reports;
      if (pose.visible) {
        ++entry.visible_reports;
        entry.last_visible_sequence = sequence_;
        entry.visible_times.push_back(now);
      }
      Trim(entry, now);
    }
  }

  // The producer ended; the message is shown by consumers. Every pose goes invalid at once.
  void SetError(std::string message) {
    std::lock_guard<std::mutex> lock(mutex_);
    error_ = std::move(message);
  }
  void ClearError() {
    std::lock_guard<std::mutex> lock(mutex_);
    error_.reset();
  }

  // Consumer side (any thread).
  PoseSnapshot Latest(Clock::time_point now = Clock::now()) const {
    std::lock_guard<std::mutex> lock(mutex_);
    PoseSnapshot snapshot;
    snapshot.sequence = sequence_;
    snapshot.frame = frame_;
    snapshot.timestamp = timestamp_;
    snapshot.error = error_;
    snapshot.tools.reserve(entries_.size());
    for (const Entry& entry : entries_) {
      ToolPoseStatus status;
      status.pose = entry.pose;
      status.reports = entry.reports;
      status.visible_reports = entry.visible_reports;
      status.last_visible_sequence = entry.last_visible_sequence;
      if (entry.reports > 0) {
        status.age_s = std::chrono::duration<double>(now - entry.last_report).count();
        status.valid = entry.pose.visible && status.age_s <= stale_after_s_ && !error_;
      }
      std::size_t recent = 0;
      for (const auto& t : entry.visible_times)
        if (std::chrono::duration<double>(now - t).count() <= rate_window_s_) ++recent;
      status.visible_rate_hz = static_cast<double>(recent) / rate_window_s_;
      snapshot.tools.push_back(std::move(status));
    }
    return snapshot;
  }

  double stale_after_s() const { return stale_after_s_; }

 private:
  struct Entry {
    ToolPose pose;
    Clock::time_point last_report{};
    std::uint64_t reports = 0, visible_reports = 0, last_visible_sequence = 0;
    std::deque<Clock::time_point> visible_times;  // within the rate window
  };

  Entry& Slot(const std::string& name) {
    for (Entry& entry : entries_)
      if (entry.pose.name == name) return entry;
    entries_.emplace_back();
    entries_.back().pose.name = name;
    return entries_.back();
  }

  void Trim(Entry& entry, Clock::time_point now) const {
    while (!entry.visible_times.empty() &&
           std::chrono::duration<double>(now - entry.visible_times.front()).count() > rate_window_s_)
      entry.visible_times.pop_front();
  }

  mutable std::mutex mutex_;
  double stale_after_s_;
  double rate_window_s_;
  std::uint64_t sequence_ = 0;
  std::string frame_;
  double timestamp_ = 0.0;
  std::deque<Entry> entries_;  // deque: references stay valid as tools are appended
  std::optional<std::string> error_;
};

}  // namespace nir
