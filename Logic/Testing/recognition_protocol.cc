// Recognition protocol of Wang, Zhong & Zhu 2022, sec. 3.2 (tools placed at random facing the rig,
// with and without interfering spheres), on synthetic detections with exact truth.
#include "Testing/recognition_protocol.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "Tracking/frame_processor.h"

namespace nir {

RecognitionProtocolResult RunRecognitionProtocol(const StereoRig& rig,
                                                 const std::vector<ToolDefinition>& tools,
                                                 const RecognitionProtocolOptions& options) {
  FrameProcessorOptions processor_options;
  processor_options.recognizer = options.recognizer;
  processor_options.pose = options.pose;
  FrameProcessor processor(rig, tools, processor_options);
  std::mt19937 rng(options.seed);
  RecognitionProtocolResult result;
  result.frames = options.frames;
  std::vector<double> recognize_ms, pose_ms;
  double marker_sq = 0.0, tip_sq = 0.0;
  int marker_n = 0, tip_n = 0;
  const int per_frame = std::min<int>(options.tools_per_frame, static_cast<int>(tools.size()));
  for (int f = 0; f < options.frames; ++f) {
    // Which tools are in this frame: a random subset of per_frame tools.
    std::vector<int> order(tools.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<ToolDefinition> present;
    std::vector<int> present_index;
    for (int k = 0; k < per_frame; ++k) {
      present.push_back(tools[order[k]]);
      present_index.push_back(order[k]);
    }
    TimingFrameOptions frame_options;
    frame_options.frames = 1;
    frame_options.loose_spheres = options.loose_spheres;
    frame_options.glints_per_view = options.glints_per_view;
    frame_options.noise_px = options.noise_px;
    frame_options.min_depth_mm = options.min_depth_mm;
    frame_options.max_depth_mm = options.max_depth_mm;
    frame_options.max_angle_deg = options.max_angle_deg;
    frame_options.seed = rng();
    const SyntheticFrame frame = MakeTimingFrames(rig, present, frame_options).front();
    const ProcessedFrame processed = processor.ProcessDetections(frame.left, frame.right);
    recognize_ms.push_back(processed.timings.recognize_ms);
    pose_ms.push_back(processed.timings.pose_ms);

    for (std::size_t t = 0; t < tools.size(); ++t) {
      const ToolPose& pose = processed.tracked.tools[t];
      const auto it = std::find(present_index.begin(), present_index.end(), static_cast<int>(t));
      if (it == present_index.end()) {
        if (pose.visible) ++result.wrong_identity;
        continue;
      }
      const std::size_t k = it - present_index.begin();
      const auto& truth = frame.truth_tracker_from_tool[k];
      const int seen = frame.markers_seen_in_both[k];
      const int min_visible = std::clamp(tools[t].min_visible_markers, 3,
                                         static_cast<int>(tools[t].markers.size()));
      const bool visible = truth && seen >= min_visible;
      const bool all = truth && seen == static_cast<int>(tools[t].markers.size());
      result.tool_frames_visible += visible;
      result.tool_frames_all_markers += all;
      if (!pose.visible) continue;
      if (!truth) {
        ++result.wrong_identity;
        continue;
      }
      double tip_error = 0.0;
      if (pose.tip && tools[t].tip) {
        tip_error = (*pose.tip - *truth * *tools[t].tip).norm();
        tip_sq += tip_error * tip_error;
        ++tip_n;
        result.tip_max_mm = std::max(result.tip_max_mm, tip_error);
      }
      for (std::size_t m = 0; m < pose.markers.size(); ++m) {
        if (!pose.markers[m]) continue;
        const double e = (*pose.markers[m] - *truth * tools[t].markers[m]).norm();
        marker_sq += e * e;
        ++marker_n;
        result.marker_max_mm = std::max(result.marker_max_mm, e);
      }
      if (tip_error > options.wrong_tip_mm) {
        ++result.wrong_tip;
        continue;
      }
      result.found += visible;
      result.found_all_markers += all;
    }
  }
  result.marker_rms_mm = marker_n ? std::sqrt(marker_sq / marker_n) : 0.0;
  result.tip_rms_mm = tip_n ? std::sqrt(tip_sq / tip_n) : 0.0;
  result.recognize = Summarize(recognize_ms);
  result.pose = Summarize(pose_ms);
  return result;
}

}  // namespace nir
