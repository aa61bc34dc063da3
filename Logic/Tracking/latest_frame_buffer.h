// Latest-value hand-over between two threads (a one-slot mailbox): the producer never waits, and a
// value the consumer has not taken yet is replaced (and counted as dropped) by a newer one, so a
// consumer that falls behind always gets the newest frame instead of queueing latency.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>

namespace nir {

template <typename T>
class LatestFrameBuffer {
 public:
  // Returns true when an unconsumed value was replaced (dropped).
  bool Put(T value) {
    bool dropped = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (closed_) return false;
      dropped = slot_.has_value();
      slot_ = std::move(value);
      if (dropped) ++dropped_;
      ++put_;
    }
    ready_.notify_one();
    return dropped;
  }

  // Blocks until a value is there (returned) or the buffer is closed and empty (nullopt).
  std::optional<T> Take() {
    std::unique_lock<std::mutex> lock(mutex_);
    ready_.wait(lock, [this] { return slot_.has_value() || closed_; });
    return TakeLocked();
  }

  // As Take(), giving up after `timeout` (nullopt).
  template <typename Rep, typename Period>
  std::optional<T> TakeFor(std::chrono::duration<Rep, Period> timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    ready_.wait_for(lock, timeout, [this] { return slot_.has_value() || closed_; });
    return TakeLocked();
  }

  // No more values: Take() returns what is left, then nullopt. Put() after Close() is ignored.
  void Close() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
    }
    ready_.notify_all();
  }

  bool closed() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return closed_;
  }
  std::uint64_t dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }
  std::uint64_t put_count() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return put_;
  }

 private:
  std::optional<T> TakeLocked() {
    std::optional<T> out;
    out.swap(slot_);
    return out;
  }

  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::optional<T> slot_;
  bool closed_ = false;
  std::uint64_t dropped_ = 0;
  std::uint64_t put_ = 0;
};

}  // namespace nir
