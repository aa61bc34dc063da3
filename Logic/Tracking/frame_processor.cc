// The synchronous per-frame pipeline of docs/architecture.md: detection in both views, recognition,
// pose. Timed with std::chrono::steady_clock.
#include "Tracking/frame_processor.h"

#include <chrono>
#include <mutex>
#include <optional>
#include <stdexcept>

#include "Recognition/tracking_mode.h"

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
    recognizer = MakeFrameRecognizer(*next, tools, options);
    rig = std::move(*next);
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
  impl_->recognizer = MakeFrameRecognizer(rig, tools, options);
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
  ViewDetections left = impl_->detector->Detect(frame.left, impl_->rig.left);
  const double detect_left_ms = MillisecondsSince(start);
  const auto right_start = std::chrono::steady_clock::now();
  ViewDetections right = impl_->detector->Detect(frame.right, impl_->rig.right);
  const double detect_right_ms = MillisecondsSince(right_start);
  ProcessedFrame result = ProcessDetections(left, right, frame.name, frame.timestamp());
  result.left = std::move(left);
  result.right = std::move(right);
  result.timings.detect_left_ms = detect_left_ms;
  result.timings.detect_right_ms = detect_right_ms;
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
  const auto pose_start = std::chrono::steady_clock::now();
  result.tracked =
      BuildTrackedFrame(impl_->tools, result.matches, impl_->options.pose, frame_name, timestamp);
  if (impl_->rig_health) impl_->rig_health->Update(result.matches, left, right, &result.tracked);
  result.timings.pose_ms = MillisecondsSince(pose_start);
  result.timings.total_ms = MillisecondsSince(start);
  result.left = left;
  result.right = right;
  if (impl_->observer) impl_->observer(result);
  return result;
}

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
