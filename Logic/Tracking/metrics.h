// Live metrics of the tracking pipeline: frame rates, per-stage and end-to-end latency (p50/p99),
// drops, tools visible. Thread-safe: the pipeline's threads and the publishers record, anyone reads
// a snapshot. Latencies go into fixed-resolution histograms (10 us bins up to 100 ms), so percentiles
// over a whole run cost constant memory.
#pragma once

#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "Capture/capture_health.h"
#include "Tracking/rig_health.h"

namespace nir {

class LatencyHistogram {
 public:
  void Add(double ms);
  void Clear();
  std::uint64_t count() const { return count_; }
  double mean_ms() const { return count_ ? sum_ms_ / static_cast<double>(count_) : 0.0; }
  double max_ms() const { return max_ms_; }
  // Nearest-rank percentile (q in [0, 1]) at bin resolution; 0 when empty.
  double Percentile(double q) const;

 private:
  static constexpr double kBinMs = 0.01;
  static constexpr std::size_t kBins = 10000;  // 100 ms; longer samples land in the last bin
  std::vector<std::uint32_t> bins_;
  std::uint64_t count_ = 0;
  double sum_ms_ = 0.0, max_ms_ = 0.0;
};

struct LatencySummary {
  std::uint64_t count = 0;
  double p50_ms = 0.0, p99_ms = 0.0, mean_ms = 0.0, max_ms = 0.0;
};
LatencySummary Summarize(const LatencyHistogram& histogram);

// Names of the latency stages, in print order.
enum class Stage {
  kQueue,       // frame available -> processing starts (time spent waiting in the latest-frame buffer)
  kDetect,      // both views
  kRecognize,
  kPose,
  kProcess,     // the whole frame function
  kAvailableToPublished,  // frame available -> handed to the publishers
  kEndToEnd,    // frame available -> TRANSFORM bytes written to a client (one sample per client)
  kCount
};
const char* ToString(Stage stage);

struct MetricsSnapshot {
  double elapsed_s = 0.0;          // of the window (or of the run for the total)
  std::uint64_t frames_captured = 0;
  std::uint64_t frames_processed = 0;
  std::uint64_t frames_dropped = 0;    // replaced in the latest-frame buffer before processing
  std::uint64_t client_frames_dropped = 0;  // dropped from full client queues (publisher-reported)
  double capture_fps = 0.0, processed_fps = 0.0;
  LatencySummary stages[static_cast<int>(Stage::kCount)];
  std::vector<std::string> tool_names;
  std::vector<double> tool_visible_fraction;  // per tool, over processed frames
  std::size_t clients = 0;
  // Live cameras: per camera losses since the start (incomplete buffers, frame ids never delivered,
  // images with no partner), state, and the left-right skew. Absent for other sources.
  std::optional<CaptureHealthSnapshot> capture;
  // Calibration health of the rig (rig_health.h), when it is checked.
  std::optional<RigHealthSnapshot> rig_health;
};

class PipelineMetrics {
 public:
  explicit PipelineMetrics(std::vector<std::string> tool_names = {});

  void RecordCaptured();
  void RecordDropped();
  void RecordLatency(Stage stage, double ms);
  // One processed frame and which tools were visible (configuration order).
  void RecordProcessed(const std::vector<bool>& tools_visible);
  void SetClientState(std::size_t clients, std::uint64_t client_frames_dropped);
  void SetCaptureHealth(const CaptureHealthSnapshot& health);
  void SetRigHealth(const RigHealthSnapshot& health);

  // Since the last TakeWindow() (and starts a new window).
  MetricsSnapshot TakeWindow();
  // Since construction.
  MetricsSnapshot Total() const;

 private:
  struct Accumulator {
    std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
    std::uint64_t captured = 0, processed = 0, dropped = 0;
    LatencyHistogram stages[static_cast<int>(Stage::kCount)];
    std::vector<std::uint64_t> visible;
  };
  MetricsSnapshot Snapshot(const Accumulator& a) const;

  mutable std::mutex mutex_;
  std::vector<std::string> tool_names_;
  Accumulator window_, total_;
  std::size_t clients_ = 0;
  std::uint64_t client_dropped_ = 0;
  std::optional<CaptureHealthSnapshot> capture_;
  std::optional<RigHealthSnapshot> rig_health_;
};

// One line for logs and STATUS messages, e.g.
// "60.0 fps (60.0 in), dropped 0/0, e2e p50 0.41 p99 0.93 ms, process p50 3.1 ms, visible ToolA 100% ..., 2 clients",
// then for cameras "; cameras: left NIRL streaming, right NIRR streaming; losses left 0 (...), ...; skew 0.21 ms",
// then when the rig is checked "; rig OK: 1.2 sigma (...)" (RigHealthSnapshot::StatusText).
std::string FormatMetricsLine(const MetricsSnapshot& snapshot);
nlohmann::json MetricsToJson(const MetricsSnapshot& snapshot);

}  // namespace nir
