// End-to-end latency of the live tracker, as `nirtrack bench` reports it: frames available at a fixed
// rate (from memory, so that neither rendering nor image decoding is measured) -> pipeline (detection,
// recognition, pose) -> OpenIGTLink server -> TRANSFORM bytes written to each of N connected TCP
// clients. One sample per frame and client: time from the frame leaving its source to send()
// returning for the last byte of that frame's TRANSFORMs.
#pragma once

#include <cstdint>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "Geometry/tool_definition.h"
#include "Sequence/stereo_frame.h"
#include "Tracking/metrics.h"
#include "Tracking/pipeline.h"

namespace nir {

struct StreamingLatencyOptions {
  double rate_hz = 210.0;     // frames offered per second
  int clients = 10;           // reading TCP clients on 127.0.0.1
  double duration_s = 3.0;    // measured run, after warm-up
  double warmup_s = 0.5;      // frames before this are not counted
  std::size_t client_queue_frames = 16;
};

struct StreamingLatencyResult {
  LatencySummary end_to_end;   // frame available -> TRANSFORM bytes written (every client)
  LatencySummary process;      // the frame function alone
  LatencySummary queue;        // waiting in the latest-frame buffer
  double offered_rate_hz = 0.0, processed_rate_hz = 0.0;
  std::uint64_t frames_offered = 0, frames_processed = 0, frames_dropped = 0, client_frames_dropped = 0;
  int clients = 0;
  int tools = 0;
};

// Loops over `frames` (timestamps rewritten as i / rate_hz) for warmup_s + duration_s. Throws
// std::invalid_argument for an empty frame list or a non-positive rate.
StreamingLatencyResult MeasureStreamingLatency(const std::vector<StereoFrame>& frames, FrameFunction function,
                                               const std::vector<ToolDefinition>& tools,
                                               const StreamingLatencyOptions& options = {});
nlohmann::json StreamingLatencyToJson(const StreamingLatencyResult& result);

}  // namespace nir
