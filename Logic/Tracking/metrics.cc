// Pipeline metrics (see metrics.h). Percentiles: nearest rank on a fixed-width histogram.
#include "Tracking/metrics.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include <fmt/format.h>

namespace nir {

void LatencyHistogram::Add(double ms) {
  if (!std::isfinite(ms)) return;
  ms = std::max(0.0, ms);
  if (bins_.empty()) bins_.assign(kBins, 0);
  const std::size_t bin = std::min(kBins - 1, static_cast<std::size_t>(ms / kBinMs));
  ++bins_[bin];
  ++count_;
  sum_ms_ += ms;
  max_ms_ = std::max(max_ms_, ms);
}

void LatencyHistogram::Clear() {
  std::fill(bins_.begin(), bins_.end(), 0);
  count_ = 0;
  sum_ms_ = max_ms_ = 0.0;
}

double LatencyHistogram::Percentile(double q) const {
  if (count_ == 0) return 0.0;
  const std::uint64_t rank =
      std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_))));
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < bins_.size(); ++i) {
    seen += bins_[i];
    if (seen >= rank) {
      if (i + 1 == bins_.size()) return max_ms_;  // the overflow bin
      return std::min(max_ms_, (static_cast<double>(i) + 0.5) * kBinMs);
    }
  }
  return max_ms_;
}

LatencySummary Summarize(const LatencyHistogram& h) {
  return {h.count(), h.Percentile(0.5), h.Percentile(0.99), h.mean_ms(), h.max_ms()};
}

const char* ToString(Stage stage) {
  switch (stage) {
    case Stage::kQueue: return "queue";
    case Stage::kDetect: return "detect";
    case Stage::kRecognize: return "recognize";
    case Stage::kPose: return "pose";
    case Stage::kProcess: return "process";
    case Stage::kAvailableToPublished: return "available_to_published";
    case Stage::kEndToEnd: return "end_to_end";
    case Stage::kCount: break;
  }
  return "?";
}

PipelineMetrics::PipelineMetrics(std::vector<std::string> tool_names) : tool_names_(std::move(tool_names)) {
  window_.visible.assign(tool_names_.size(), 0);
  total_.visible.assign(tool_names_.size(), 0);
}

void PipelineMetrics::RecordCaptured() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++window_.captured;
  ++total_.captured;
}

void PipelineMetrics::RecordDropped() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++window_.dropped;
  ++total_.dropped;
}

void PipelineMetrics::RecordLatency(Stage stage, double ms) {
  std::lock_guard<std::mutex> lock(mutex_);
  window_.stages[static_cast<int>(stage)].Add(ms);
  total_.stages[static_cast<int>(stage)].Add(ms);
}

void PipelineMetrics::RecordProcessed(const std::vector<bool>& tools_visible) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++window_.processed;
  ++total_.processed;
  for (std::size_t i = 0; i < tools_visible.size() && i < tool_names_.size(); ++i) {
    window_.visible[i] += tools_visible[i];
    total_.visible[i] += tools_visible[i];
  }
}

void PipelineMetrics::SetClientState(std::size_t clients, std::uint64_t client_frames_dropped) {
  std::lock_guard<std::mutex> lock(mutex_);
  clients_ = clients;
  client_dropped_ = client_frames_dropped;
}

void PipelineMetrics::SetCaptureHealth(const CaptureHealthSnapshot& health) {
  std::lock_guard<std::mutex> lock(mutex_);
  capture_ = health;
}

void PipelineMetrics::SetRigHealth(const RigHealthSnapshot& health) {
  std::lock_guard<std::mutex> lock(mutex_);
  rig_health_ = health;
}

MetricsSnapshot PipelineMetrics::Snapshot(const Accumulator& a) const {
  MetricsSnapshot s;
  s.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - a.start).count();
  s.frames_captured = a.captured;
  s.frames_processed = a.processed;
  s.frames_dropped = a.dropped;
  s.client_frames_dropped = client_dropped_;
  if (s.elapsed_s > 0) {
    s.capture_fps = static_cast<double>(a.captured) / s.elapsed_s;
    s.processed_fps = static_cast<double>(a.processed) / s.elapsed_s;
  }
  for (int i = 0; i < static_cast<int>(Stage::kCount); ++i) s.stages[i] = Summarize(a.stages[i]);
  s.tool_names = tool_names_;
  for (std::size_t i = 0; i < tool_names_.size(); ++i)
    s.tool_visible_fraction.push_back(a.processed ? static_cast<double>(a.visible[i]) / static_cast<double>(a.processed) : 0.0);
  s.clients = clients_;
  s.capture = capture_;
  s.rig_health = rig_health_;
  return s;
}

MetricsSnapshot PipelineMetrics::TakeWindow() {
  std::lock_guard<std::mutex> lock(mutex_);
  MetricsSnapshot s = Snapshot(window_);
  window_.start = std::chrono::steady_clock::now();
  window_.captured = window_.processed = window_.dropped = 0;
  for (auto& h : window_.stages) h.Clear();
  std::fill(window_.visible.begin(), window_.visible.end(), 0);
  return s;
}

MetricsSnapshot PipelineMetrics::Total() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return Snapshot(total_);
}

std::string FormatMetricsLine(const MetricsSnapshot& s) {
  const auto& e2e = s.stages[static_cast<int>(Stage::kEndToEnd)];
  const auto& proc = s.stages[static_cast<int>(Stage::kProcess)];
  std::string line = fmt::format("{:.1f} fps ({:.1f} in), dropped {} frames, {} client frames; ",
                                 s.processed_fps, s.capture_fps, s.frames_dropped, s.client_frames_dropped);
  line += fmt::format("process p50 {:.2f} p99 {:.2f} ms; ", proc.p50_ms, proc.p99_ms);
  if (e2e.count) line += fmt::format("end-to-end p50 {:.2f} p99 {:.2f} ms; ", e2e.p50_ms, e2e.p99_ms);
  line += "visible";
  for (std::size_t i = 0; i < s.tool_names.size(); ++i)
    line += fmt::format(" {} {:.0f}%", s.tool_names[i], 100.0 * s.tool_visible_fraction[i]);
  line += fmt::format("; {} client{}", s.clients, s.clients == 1 ? "" : "s");
  if (s.capture) line += "; " + s.capture->StatusText();
  if (s.rig_health) line += "; " + s.rig_health->StatusText();
  return line;
}

nlohmann::json MetricsToJson(const MetricsSnapshot& s) {
  nlohmann::json j;
  j["elapsed_s"] = s.elapsed_s;
  j["frames_captured"] = s.frames_captured;
  j["frames_processed"] = s.frames_processed;
  j["frames_dropped"] = s.frames_dropped;
  j["client_frames_dropped"] = s.client_frames_dropped;
  j["capture_fps"] = s.capture_fps;
  j["processed_fps"] = s.processed_fps;
  j["clients"] = s.clients;
  nlohmann::json stages = nlohmann::json::object();
  for (int i = 0; i < static_cast<int>(Stage::kCount); ++i) {
    const auto& st = s.stages[i];
    stages[ToString(static_cast<Stage>(i))] = {{"count", st.count}, {"p50_ms", st.p50_ms}, {"p99_ms", st.p99_ms},
                                                {"mean_ms", st.mean_ms}, {"max_ms", st.max_ms}};
  }
  j["latency"] = stages;
  nlohmann::json visible = nlohmann::json::object();
  for (std::size_t i = 0; i < s.tool_names.size(); ++i) visible[s.tool_names[i]] = s.tool_visible_fraction[i];
  j["tool_visible_fraction"] = visible;
  if (s.capture) j["cameras"] = CaptureHealthToJson(*s.capture);
  if (s.rig_health) j["rig_health"] = RigHealthToJson(*s.rig_health);
  return j;
}

}  // namespace nir
