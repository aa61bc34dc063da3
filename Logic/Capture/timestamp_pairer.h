// Pairs the images of two cameras into stereo exposures by their timestamps, whatever triggers them
// (free-run, software or a shared hardware line). With cameras that expose together (a shared
// trigger), pairs can also be matched by frame id relative to each camera's first paired frame,
// cross-checked with the timestamps: a lost frame on one side then leaves its partner unpaired
// instead of shifting every later pair, and a pair whose ids agree but whose times do not makes the
// pairer fall back to time and re-lock the id offset on the next pair. Each camera's images arrive in time order, so a
// greedy merge of the two queues is optimal when the tolerance is at most half the frame period: the
// oldest image that has no partner within the tolerance can never get one and is dropped.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <utility>

#include <opencv2/core.hpp>

namespace nir {

struct TimedImage {
  double time_s = 0.0;   // on a clock shared by both cameras
  cv::Mat image;
  std::uint64_t frame_id = 0;
};

class TimestampPairer {
 public:
  // tolerance_s: the largest |t_left - t_right| of a pair. max_pending: images kept per side while
  // the other side is silent (oldest dropped beyond it). Throws std::invalid_argument if
  // tolerance_s <= 0 or max_pending == 0.
  explicit TimestampPairer(double tolerance_s, std::size_t max_pending = 16, bool by_frame_id = false);
  // One camera's ids restart (it was reopened): the id offset is found again from time.
  void Rebase() { locked_ = false; }
  void ClearLeft() { dropped_left_ += left_.size(); left_.clear(); }
  void ClearRight() { dropped_right_ += right_.size(); right_.clear(); }

  void PushLeft(TimedImage image);
  void PushRight(TimedImage image);
  // The oldest pair within tolerance, dropping unpairable images on the way; nullopt if no pair can
  // be formed yet.
  std::optional<std::pair<TimedImage, TimedImage>> PopPair();

  bool left_pending() const { return !left_.empty(); }
  bool right_pending() const { return !right_.empty(); }
  std::size_t dropped_left() const { return dropped_left_; }
  std::size_t dropped_right() const { return dropped_right_; }
  double tolerance_s() const { return tolerance_s_; }

 private:
  double tolerance_s_;
  std::size_t max_pending_;
  std::deque<TimedImage> left_, right_;
  std::size_t dropped_left_ = 0, dropped_right_ = 0;
  bool by_frame_id_ = false, locked_ = false;
  std::int64_t id_offset_ = 0;  // right id - left id of the exposures locked together
};

}  // namespace nir
