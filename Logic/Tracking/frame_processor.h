// The synchronous per-frame pipeline: StereoFrame -> marker detections in both views -> recognition
// -> pose -> TrackedFrame, with the time each stage took. Owns no threads: the threaded pipeline
// (nirtrack serve) runs one FrameProcessor per worker, or one behind a queue.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "Detection/marker_detector.h"
#include "Detection/marker_observation.h"
#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Geometry/tool_pose.h"
#include "Reconstruction/tool_pose_estimation.h"
#include "Recognition/recognizer.h"
#include "Recognition/tool_match.h"
#include "Sequence/stereo_frame.h"
#include "Tracking/rig_health.h"

namespace nir {

struct FrameProcessorOptions {
  std::string detector = "default";     // MakeMarkerDetector name: "default" or "paper"
  std::string recognizer = "default";   // MakeRecognizer name: "default", "tracking" or "paper"
  // With the default recognizer, > 1 runs it in tracking mode (Recognition/tracking_mode.h) with a
  // full search at least every this many frames; 1: a full search every frame.
  int full_search_every = 1;
  // In tracking mode, the frames it verifies are detected only around the tracked tools' predicted
  // markers (Tracking/detection_windows.h); every full search detects the whole image. false: the
  // whole image every frame.
  bool windowed_detection = true;
  PoseOptions pose;                     // pose method, gates, reference tool
};

// Wall-clock milliseconds per stage (steady_clock), for metrics and `nirtrack bench`.
struct StageTimings {
  double detect_left_ms = 0.0;
  double detect_right_ms = 0.0;
  double recognize_ms = 0.0;
  double pose_ms = 0.0;
  double total_ms = 0.0;  // the whole Process call
};

struct ProcessedFrame {
  TrackedFrame tracked;         // every configured tool, in configuration order
  ViewDetections left, right;   // what the detector reported
  FrameMatches matches;         // what the recognizer reported
  StageTimings timings;
  // False when only tracking mode's windows were detected (left and right then hold no marker outside
  // them: what nothing tracked explains was not looked for in this frame).
  bool whole_image_detected = true;
  double detected_fraction = 1.0;  // of both images' pixels, the windows' area when not whole (overlaps counted twice)
};

class FrameProcessor {
 public:
  // Throws std::invalid_argument for an unknown detector or recognizer name, an empty tool list, or a
  // reference tool that is not configured.
  FrameProcessor(StereoRig rig, std::vector<ToolDefinition> tools,
                 FrameProcessorOptions options = {});
  ~FrameProcessor();
  FrameProcessor(FrameProcessor&&) noexcept;
  FrameProcessor& operator=(FrameProcessor&&) noexcept;

  // Detects, recognizes and estimates poses for one frame. tracked.frame = frame.name,
  // tracked.timestamp = frame.timestamp(). Throws std::invalid_argument (from the detector) when an
  // image does not match the rig's camera size or type. Call from one thread at a time.
  ProcessedFrame Process(const StereoFrame& frame);
  // The same from detections already made (skips detection; detect timings are 0).
  ProcessedFrame ProcessDetections(const ViewDetections& left, const ViewDetections& right,
                                   const std::string& frame_name = "", double timestamp = 0.0);

  // Checks every frame's tracked tools against the rig (rig_health.h), which may make them not
  // visible; nullptr (the default): no check.
  void SetRigHealthMonitor(std::shared_ptr<RigHealthMonitor> monitor);
  // A new rig (a refinement applied) for the frames from the next call on. Any thread; the cameras'
  // intrinsics and sizes must stay (std::invalid_argument otherwise).
  void SetRig(StereoRig rig);
  // true: every frame from the next on is detected whole (e.g. while markers no tool explains are
  // being collected); false (the default): as the options say. Any thread.
  void SetWholeImageDetection(bool whole);
  // Called with every processed frame, after the rig check, on the processing thread (set before
  // processing starts).
  void SetProcessedFrameObserver(std::function<void(const ProcessedFrame&)> observer);

  const StereoRig& rig() const;  // the processing thread's

  const std::vector<ToolDefinition>& tools() const;
  const FrameProcessorOptions& options() const;

 private:
  // Pose, rig check and observer, once the matches and detections are in result.
  void FinishFrame(const std::string& frame_name, double timestamp, ProcessedFrame* result);

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nir
