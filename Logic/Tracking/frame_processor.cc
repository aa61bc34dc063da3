// The synchronous per-frame pipeline of docs/architecture.md: detection in both views, recognition,
// pose. Timed with std::chrono::steady_clock.
#include "Tracking/frame_processor.h"

#include <atomic>
#include <chrono>
#include <mutex>
#include <optional>
#include <stdexcept>

#include "Recognition/tracking_mode.h"
#include "Tracking/detection_windows.h"

namespace nir {
namespace {

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

std::unique_ptr<Recognizer> MakeFrameRecognizer(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                                                const FrameProcessorOptions& options) {
  if (options.recognizer == "default" && options.full_search_every > 1) {
    TrackingModeOptions tracking;
    tracking.full_search_every = options.full_search_every;
    return std::make_unique<TrackingRecognizer>(rig, tools, tracking);
  }
  return MakeRecognizer(options.recognizer, rig, tools);
}

struct FrameProcessor::Impl {
  StereoRig rig;
  std::vector<ToolDefinition> tools;
  FrameProcessorOptions options;
  std::unique_ptr<MarkerDetector> detector;
  std::unique_ptr<Recognizer> recognizer;
  TrackingRecognizer* tracking = nullptr;  // recognizer, when it is tracking mode's
  std::atomic<bool> whole_image{false};    // SetWholeImageDetection
  std::shared_ptr<RigHealthMonitor> rig_health;
  std::function<void(const ProcessedFrame&)> observer;
  std::mutex pending_mutex;
  std::optional<StereoRig> pending_rig;
  StereoRig cameras;  // the rig as constructed, never changed: SetRig's intrinsics check reads it

  // A rig set from another thread takes effect here, between frames.
  void ApplyPendingRig() {
    std::optional<StereoRig> next;
    {
      std::lock_guard<std::mutex> lock(pending_mutex);
      next.swap(pending_rig);
    }
    if (!next) return;
    SetRecognizer(MakeFrameRecognizer(*next, tools, options));
    rig = std::move(*next);
  }

  void SetRecognizer(std::unique_ptr<Recognizer> made) {
    recognizer = std::move(made);
    tracking = dynamic_cast<TrackingRecognizer*>(recognizer.get());
  }

  // Tracking mode's windows for this frame, when it will verify predictions and windows are wanted.
  std::optional<DetectionWindows> Windows() const {
    if (!tracking || !options.windowed_detection || whole_image.load(std::memory_order_relaxed)) return std::nullopt;
    const std::vector<PredictedTool> predicted = tracking->PlannedPredictions();
    if (predicted.empty()) return std::nullopt;
    DetectionWindowOptions window_options;
    window_options.evidence_margin_mm = tracking->evidence_margin_mm();
    return PredictedDetectionWindows(rig, tracking->evidence_points(), predicted, window_options);
  }
};

FrameProcessor::FrameProcessor(StereoRig rig, std::vector<ToolDefinition> tools,
                               FrameProcessorOptions options)
    : impl_(std::make_unique<Impl>()) {
  if (tools.empty()) throw std::invalid_argument("FrameProcessor: no tools configured");
  if (options.pose.reference_tool) {
    bool found = false;
    for (const auto& tool : tools) found = found || tool.name == *options.pose.reference_tool;
    if (!found)
      throw std::invalid_argument("reference tool '" + *options.pose.reference_tool +
                                  "' is not one of the configured tools");
    for (const auto& tool : tools)
      if (tool.name == *options.pose.reference_tool && tool.dof == 5)
        throw std::invalid_argument("reference tool '" + tool.name + "' is a 5-DOF tool: its roll is unknown");
  }
  impl_->detector = MakeMarkerDetector(options.detector);
  if (options.full_search_every < 1) throw std::invalid_argument("FrameProcessor: full_search_every must be at least 1");
  impl_->SetRecognizer(MakeFrameRecognizer(rig, tools, options));
  impl_->cameras = rig;
  impl_->rig = std::move(rig);
  impl_->tools = std::move(tools);
  impl_->options = std::move(options);
}

FrameProcessor::~FrameProcessor() = default;
FrameProcessor::FrameProcessor(FrameProcessor&&) noexcept = default;
FrameProcessor& FrameProcessor::operator=(FrameProcessor&&) noexcept = default;

ProcessedFrame FrameProcessor::Process(const StereoFrame& frame) {
  impl_->ApplyPendingRig();
  const auto start = std::chrono::steady_clock::now();
  StageTimings timings;
  const auto detect = [&](ViewDetections* left, ViewDetections* right, const DetectionWindows* windows) {
    const auto left_start = std::chrono::steady_clock::now();
    *left = windows ? impl_->detector->DetectInWindows(frame.left, impl_->rig.left, windows->left)
                    : impl_->detector->Detect(frame.left, impl_->rig.left);
    timings.detect_left_ms += MillisecondsSince(left_start);
    const auto right_start = std::chrono::steady_clock::now();
    *right = windows ? impl_->detector->DetectInWindows(frame.right, impl_->rig.right, windows->right)
                     : impl_->detector->Detect(frame.right, impl_->rig.right);
    timings.detect_right_ms += MillisecondsSince(right_start);
  };
  ViewDetections left, right;
  ProcessedFrame result;
  if (const std::optional<DetectionWindows> windows = impl_->Windows()) {
    detect(&left, &right, &*windows);
    const auto recognize_start = std::chrono::steady_clock::now();
    std::optional<FrameMatches> tracked = impl_->tracking->TryTracked(left, right, /*whole_image=*/false);
    if (!tracked) {
      // A tool lost from its windows, or an inconsistency: both need the whole image.
      timings.recognize_ms += MillisecondsSince(recognize_start);
      detect(&left, &right, nullptr);
      const auto search_start = std::chrono::steady_clock::now();
      if (impl_->tracking->needs_whole_image()) tracked = impl_->tracking->TryTracked(left, right);
      if (!tracked) tracked = impl_->tracking->SearchFully(left, right);
      timings.recognize_ms += MillisecondsSince(search_start);
    } else {
      timings.recognize_ms += MillisecondsSince(recognize_start);
      result.whole_image_detected = false;
      result.detected_fraction = windows->area_fraction;
    }
    result.matches = std::move(*tracked);
  } else {
    detect(&left, &right, nullptr);
    const auto recognize_start = std::chrono::steady_clock::now();
    result.matches = impl_->recognizer->Recognize(left, right);
    timings.recognize_ms = MillisecondsSince(recognize_start);
  }
  result.left = std::move(left);
  result.right = std::move(right);
  result.timings = timings;
  FinishFrame(frame.name, frame.timestamp(), &result);
  result.timings.total_ms = MillisecondsSince(start);
  return result;
}

ProcessedFrame FrameProcessor::ProcessDetections(const ViewDetections& left,
                                                 const ViewDetections& right,
                                                 const std::string& frame_name, double timestamp) {
  impl_->ApplyPendingRig();
  ProcessedFrame result;
  const auto start = std::chrono::steady_clock::now();
  result.matches = impl_->recognizer->Recognize(left, right);
  result.timings.recognize_ms = MillisecondsSince(start);
  result.left = left;
  result.right = right;
  FinishFrame(frame_name, timestamp, &result);
  result.timings.total_ms = MillisecondsSince(start);
  return result;
}

void FrameProcessor::FinishFrame(const std::string& frame_name, double timestamp, ProcessedFrame* result) {
  const auto pose_start = std::chrono::steady_clock::now();
  result->tracked = BuildTrackedFrame(impl_->tools, result->matches, impl_->options.pose, frame_name, timestamp);
  if (impl_->rig_health) impl_->rig_health->Update(result->matches, result->left, result->right, &result->tracked);
  result->timings.pose_ms = MillisecondsSince(pose_start);
  if (impl_->observer) impl_->observer(*result);
}

void FrameProcessor::SetWholeImageDetection(bool whole) { impl_->whole_image.store(whole); }

void FrameProcessor::SetRigHealthMonitor(std::shared_ptr<RigHealthMonitor> monitor) {
  impl_->rig_health = std::move(monitor);
}

void FrameProcessor::SetRig(StereoRig rig) {
  const auto same_camera = [](const CameraModel& a, const CameraModel& b) {
    return a.width() == b.width() && a.height() == b.height() && a.camera_matrix() == b.camera_matrix() &&
           a.distortion() == b.distortion();
  };
  if (!same_camera(rig.left, impl_->cameras.left) || !same_camera(rig.right, impl_->cameras.right))
    throw std::invalid_argument("FrameProcessor::SetRig: the cameras' intrinsics or sizes changed");
  std::lock_guard<std::mutex> lock(impl_->pending_mutex);
  impl_->pending_rig = std::move(rig);
}

void FrameProcessor::SetProcessedFrameObserver(std::function<void(const ProcessedFrame&)> observer) {
  impl_->observer = std::move(observer);
}

const StereoRig& FrameProcessor::rig() const { return impl_->rig; }
const std::vector<ToolDefinition>& FrameProcessor::tools() const { return impl_->tools; }
const FrameProcessorOptions& FrameProcessor::options() const { return impl_->options; }

}  // namespace nir
