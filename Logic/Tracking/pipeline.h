// The threaded tracking pipeline of `nirtrack serve`: a capture thread pulls frames from a
// FrameSource into a LatestFrameBuffer; a processing thread takes the newest frame, runs the frame
// function (detection -> recognition -> pose, FrameProcessor::Process) and hands the TrackedFrame to
// the publishers (the OpenIGTLink server, ...), which must not block. When processing falls behind,
// old frames are replaced in the buffer and counted, never queued into latency. Timestamps are the
// source's, or with PipelineOptions::utc_capture_timestamps the frame's capture time in UTC seconds:
// the steady-clock time the frame left its source, converted with one steady->system clock offset
// taken at Start() (so frame times never jump when the wall clock is set; PlusServer likewise sends
// UTC, vtkPlusOpenIGTLinkServer::SendTrackedFrame).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "Capture/frame_source.h"
#include "Geometry/tool_pose.h"
#include "Sequence/stereo_frame.h"
#include "Tracking/frame_processor.h"
#include "Tracking/latest_frame_buffer.h"
#include "Tracking/metrics.h"

namespace nir {

using SteadyTime = std::chrono::steady_clock::time_point;

// A frame and when it became available (steady clock, right after the source returned it).
struct CapturedFrame {
  StereoFrame frame;
  SteadyTime available;
};

// What a frame function returns: the tracked frame and, when known, the stage timings.
struct FrameResult {
  TrackedFrame tracked;
  std::optional<StageTimings> timings;
};
using FrameFunction = std::function<FrameResult(const StereoFrame&)>;
// Adapters: a FrameProcessor (kept alive by the function), or any TrackedFrame(const StereoFrame&).
FrameFunction MakeFrameFunction(std::shared_ptr<FrameProcessor> processor);
FrameFunction MakeFrameFunction(std::function<TrackedFrame(const StereoFrame&)> function);

struct PublishedFrame {
  const TrackedFrame& tracked;
  std::int64_t index;     // the source's frame index
  SteadyTime available;   // when the frame left its source
  const StereoFrame& stereo;  // the images the frame was tracked from (for recording)
};
using Publisher = std::function<void(const PublishedFrame&)>;

struct PipelineOptions {
  std::int64_t max_frames = 0;  // stop the source after this many frames; 0: no limit
  bool utc_capture_timestamps = false;  // TrackedFrame::timestamp = UTC seconds of `available`
};

// UTC seconds of a steady-clock time, given system_clock - steady_clock measured once.
double UtcSeconds(SteadyTime t, std::chrono::nanoseconds system_minus_steady);
std::chrono::nanoseconds SystemMinusSteady();

class Pipeline {
 public:
  Pipeline(std::unique_ptr<FrameSource> source, FrameFunction function,
           std::vector<std::string> tool_names, PipelineOptions options = {});
  ~Pipeline();  // Stop()
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  void AddPublisher(Publisher publisher);  // before Start()
  void Start();
  // Asks both threads to finish and joins them. A capture thread blocked in FrameSource::Next()
  // returns when the source does (a live source within one frame period or its timeout).
  void Stop();
  // True once the source has ended (or failed) and every frame taken has been published.
  bool finished() const { return finished_; }
  // Blocks until finished() or `timeout`; returns finished().
  bool WaitFinished(std::chrono::milliseconds timeout);
  // The source's or the frame function's failure, if one ended the pipeline.
  std::optional<std::string> error() const;

  PipelineMetrics& metrics() { return metrics_; }
  std::string source_description() const { return source_description_; }

 private:
  void CaptureLoop();
  void ProcessLoop();
  void Fail(const std::string& what);

  std::unique_ptr<FrameSource> source_;
  FrameFunction function_;
  PipelineOptions options_;
  std::vector<Publisher> publishers_;
  LatestFrameBuffer<CapturedFrame> buffer_;
  PipelineMetrics metrics_;
  std::string source_description_;
  std::chrono::nanoseconds system_minus_steady_{0};
  std::atomic<bool> stop_{false};
  std::atomic<bool> finished_{false};
  std::thread capture_thread_, process_thread_;
  mutable std::mutex mutex_;
  std::condition_variable finished_cv_;
  std::optional<std::string> error_;
};

}  // namespace nir
