// Greedy in-order pairing of two timestamped streams (see timestamp_pairer.h for why it is optimal).
#include "Capture/timestamp_pairer.h"

#include <cmath>
#include <stdexcept>

namespace nir {

TimestampPairer::TimestampPairer(double tolerance_s, std::size_t max_pending, bool by_frame_id)
    : tolerance_s_(tolerance_s), max_pending_(max_pending), by_frame_id_(by_frame_id) {
  if (!(tolerance_s > 0.0)) throw std::invalid_argument("pairing tolerance must be > 0 s");
  if (max_pending == 0) throw std::invalid_argument("pairing queue length must be > 0");
}

void TimestampPairer::PushLeft(TimedImage image) {
  left_.push_back(std::move(image));
  while (left_.size() > max_pending_) {
    left_.pop_front();
    ++dropped_left_;
  }
}

void TimestampPairer::PushRight(TimedImage image) {
  right_.push_back(std::move(image));
  while (right_.size() > max_pending_) {
    right_.pop_front();
    ++dropped_right_;
  }
}

std::optional<std::pair<TimedImage, TimedImage>> TimestampPairer::PopPair() {
  while (!left_.empty() && !right_.empty()) {
    const double dt = left_.front().time_s - right_.front().time_s;
    if (by_frame_id_ && locked_) {
      std::int64_t relative = std::int64_t(right_.front().frame_id) - std::int64_t(left_.front().frame_id) - id_offset_;
      // GigE Vision 1.x block ids wrap from 65535 to 1: compare 16-bit ids modulo 65535.
      if (left_.front().frame_id <= 0xFFFF && right_.front().frame_id <= 0xFFFF)
        relative = ((relative % 65535) + 65535 + 32767) % 65535 - 32767;
      if (relative == 0 && std::abs(dt) > tolerance_s_) {
        locked_ = false;  // ids agree, times do not: the offset no longer holds
        continue;
      }
      if (relative == 0) {
        std::pair<TimedImage, TimedImage> pair{std::move(left_.front()), std::move(right_.front())};
        left_.pop_front();
        right_.pop_front();
        return pair;
      }
      // The side with the lower relative id lost its partner.
      if (relative > 0) {
        left_.pop_front();
        ++dropped_left_;
      } else {
        right_.pop_front();
        ++dropped_right_;
      }
      continue;
    }
    if (std::abs(dt) <= tolerance_s_) {
      if (by_frame_id_) {
        id_offset_ = std::int64_t(right_.front().frame_id) - std::int64_t(left_.front().frame_id);
        locked_ = true;
      }
      std::pair<TimedImage, TimedImage> pair{std::move(left_.front()), std::move(right_.front())};
      left_.pop_front();
      right_.pop_front();
      return pair;
    }
    // The older image's partner would have arrived before the other side's front: it has none.
    if (dt < 0) {
      left_.pop_front();
      ++dropped_left_;
    } else {
      right_.pop_front();
      ++dropped_right_;
    }
  }
  return std::nullopt;
}

}  // namespace nir
