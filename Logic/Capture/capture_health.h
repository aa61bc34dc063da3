// How the cameras of a live source are doing, shared between the capture thread (which writes it)
// and whoever reports it (serve's status line and STATUS messages, record's summary, the module):
// per camera state and reason, every loss counted, and the measured left-right skew. Thread-safe.
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace nir {

struct CameraHealth {
  std::string side;    // "left" or "right"
  std::string name;    // serial, or the id the camera was asked by
  std::string state = "streaming";  // "streaming", "lost" (gone, being reopened), "stalled" (answers, no images)
  std::string reason;  // why it is not streaming, e.g. "stopped answering", "no trigger arriving on Line0"
  double down_for_s = 0.0;   // since its last image, while not streaming
  int reconnects = 0;        // reopened after an outage
  int reopen_attempts = 0;   // during the current outage
  std::uint64_t images = 0;      // complete images received
  std::uint64_t incomplete = 0;  // buffers with missing packets (packet loss), all openings summed
  std::uint64_t missing = 0;     // frame ids never delivered
  std::uint64_t unpaired = 0;    // complete images with no partner from the other camera
  std::uint64_t losses() const { return incomplete + missing + unpaired; }
};

struct CaptureHealthSnapshot {
  std::vector<CameraHealth> cameras;  // left, right
  std::uint64_t pairs = 0;
  // Left minus right exposure time over the recent pairs (device clocks mapped to the host clock
  // where the cameras have them), ms.
  double skew_ms = 0.0, skew_abs_max_ms = 0.0, skew_spread_ms = 0.0;
  std::string warning;          // the latest warning, e.g. the cameras are not synchronised
  std::uint64_t generation = 0; // changes whenever a state or the warning changes
  bool streaming() const;
  // One line, e.g. "cameras: left NIRL streaming, right NIRR LOST 1.2 s (stopped answering; reopening,
  // attempt 3); losses left 0, right 4 (3 incomplete, 0 missing, 1 unpaired); skew 0.21 ms".
  std::string StatusText() const;
};

// {"left": {"name", "state", "reason", "reconnects", "images", "incomplete", "missing", "unpaired",
// "losses"}, "right": {...}, "pairs", "skew_ms", "skew_abs_max_ms", "skew_spread_ms", "warning"}.
nlohmann::json CaptureHealthToJson(const CaptureHealthSnapshot& snapshot);

class CaptureHealth {
 public:
  CaptureHealthSnapshot Snapshot() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return snapshot_;
  }
  template <typename F>
  void Update(F&& change) {
    std::lock_guard<std::mutex> lock(mutex_);
    change(snapshot_);
  }

 private:
  mutable std::mutex mutex_;
  CaptureHealthSnapshot snapshot_;
};

}  // namespace nir
