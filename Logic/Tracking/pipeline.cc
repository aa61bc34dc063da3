// Two-thread latest-frame pipeline (see pipeline.h).
#include "Tracking/pipeline.h"

#include <spdlog/spdlog.h>

#include <exception>

namespace nir {
namespace {
double MsBetween(SteadyTime a, SteadyTime b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}
}  // namespace

std::chrono::nanoseconds SystemMinusSteady() {
  const auto steady = std::chrono::steady_clock::now();
  const auto system = std::chrono::system_clock::now();
  return std::chrono::duration_cast<std::chrono::nanoseconds>(system.time_since_epoch()) -
         std::chrono::duration_cast<std::chrono::nanoseconds>(steady.time_since_epoch());
}

double UtcSeconds(SteadyTime t, std::chrono::nanoseconds system_minus_steady) {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()) + system_minus_steady;
  return std::chrono::duration<double>(ns).count();
}

FrameFunction MakeFrameFunction(std::shared_ptr<FrameProcessor> processor) {
  return [processor](const StereoFrame& frame) {
    ProcessedFrame processed = processor->Process(frame);
    return FrameResult{std::move(processed.tracked), processed.timings};
  };
}

FrameFunction MakeFrameFunction(std::function<TrackedFrame(const StereoFrame&)> function) {
  return [function](const StereoFrame& frame) { return FrameResult{function(frame), std::nullopt}; };
}

Pipeline::Pipeline(std::unique_ptr<FrameSource> source, FrameFunction function,
                   std::vector<std::string> tool_names, PipelineOptions options)
    : source_(std::move(source)),
      function_(std::move(function)),
      options_(options),
      metrics_(std::move(tool_names)),
      source_description_(source_ ? source_->Describe() : "") {}

Pipeline::~Pipeline() { Stop(); }

void Pipeline::AddPublisher(Publisher publisher) { publishers_.push_back(std::move(publisher)); }

void Pipeline::Start() {
  if (capture_thread_.joinable()) return;
  system_minus_steady_ = SystemMinusSteady();
  capture_thread_ = std::thread([this] { CaptureLoop(); });
  process_thread_ = std::thread([this] { ProcessLoop(); });
}

void Pipeline::Stop() {
  stop_ = true;
  if (source_) source_->Interrupt();  // a live source waiting for a camera returns
  buffer_.Close();
  if (capture_thread_.joinable()) capture_thread_.join();
  if (process_thread_.joinable()) process_thread_.join();
}

bool Pipeline::WaitFinished(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  finished_cv_.wait_for(lock, timeout, [this] { return finished_.load(); });
  return finished_;
}

std::optional<std::string> Pipeline::error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return error_;
}

void Pipeline::Fail(const std::string& what) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!error_) error_ = what;
  }
  spdlog::error("{}", what);
}

void Pipeline::CaptureLoop() {
  std::int64_t delivered = 0;
  try {
    while (!stop_) {
      if (options_.max_frames > 0 && delivered >= options_.max_frames) break;
      std::optional<StereoFrame> frame = source_->Next();
      if (!frame) break;  // end of a finite source
      const SteadyTime available = std::chrono::steady_clock::now();
      ++delivered;
      metrics_.RecordCaptured();
      if (buffer_.Put(CapturedFrame{std::move(*frame), available})) metrics_.RecordDropped();
    }
  } catch (const std::exception& e) {
    Fail(std::string("source ") + source_description_ + ": " + e.what());
  }
  buffer_.Close();
}

void Pipeline::ProcessLoop() {
  while (true) {
    std::optional<CapturedFrame> captured = buffer_.Take();
    if (!captured) break;  // closed and drained
    const SteadyTime start = std::chrono::steady_clock::now();
    metrics_.RecordLatency(Stage::kQueue, MsBetween(captured->available, start));
    FrameResult result;
    try {
      result = function_(captured->frame);
    } catch (const std::exception& e) {
      Fail("frame " + captured->frame.name + ": " + e.what());
      stop_ = true;
      buffer_.Close();
      break;
    }
    const SteadyTime processed = std::chrono::steady_clock::now();
    metrics_.RecordLatency(Stage::kProcess, MsBetween(start, processed));
    if (result.timings) {
      metrics_.RecordLatency(Stage::kDetect, result.timings->detect_left_ms + result.timings->detect_right_ms);
      metrics_.RecordLatency(Stage::kRecognize, result.timings->recognize_ms);
      metrics_.RecordLatency(Stage::kPose, result.timings->pose_ms);
    }
    std::vector<bool> visible;
    for (const auto& tool : result.tracked.tools) visible.push_back(tool.visible);
    metrics_.RecordProcessed(visible);
    if (options_.utc_capture_timestamps)
      result.tracked.timestamp = UtcSeconds(captured->available, system_minus_steady_);
    const PublishedFrame published{result.tracked, captured->frame.index, captured->available, captured->frame};
    for (const auto& publish : publishers_) publish(published);
    metrics_.RecordLatency(Stage::kAvailableToPublished, MsBetween(captured->available, std::chrono::steady_clock::now()));
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    finished_ = true;
  }
  finished_cv_.notify_all();
}

}  // namespace nir
