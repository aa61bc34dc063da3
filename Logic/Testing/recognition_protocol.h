// The paper's recognition protocol (sec. 3.2) on synthetic detections, through recognition and pose
// (FrameProcessor::ProcessDetections): each frame two tools drawn at random from the configured ones,
// placed at random facing the rig (within 50 degrees, 1.2-1.8 m), optionally with loose spheres and
// glints; counts found / missed / wrong tool-frames against the truth, and the marker and tip errors.
// The rendered version of the same protocol (images through the detector) is Evaluation's recognition
// experiment and the rendered case of Tracking's benchmark.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Reconstruction/tool_pose_estimation.h"
#include "Testing/recognition_timing.h"

namespace nir {

struct RecognitionProtocolOptions {
  int frames = 1000;
  int tools_per_frame = 2;
  int loose_spheres = 0;
  int glints_per_view = 0;
  // Centre noise, px (1 sigma per coordinate). Rendered frames through the default detector give
  // fiducial errors of ~0.01 mm, i.e. centres good to ~0.02 px; 0.05 px is a harsher setting.
  double noise_px = 0.02;
  double min_depth_mm = 1200.0, max_depth_mm = 1800.0;
  double max_angle_deg = 50.0;
  std::uint32_t seed = 1;
  std::string recognizer = "default";
  PoseOptions pose;
  double wrong_tip_mm = 2.0;  // a reported tip farther than this from the truth is a wrong pose
};

struct RecognitionProtocolResult {
  int frames = 0;
  int tool_frames_visible = 0;       // in the scene, >= min_visible markers detected in both views
  int tool_frames_all_markers = 0;   // of those, every marker detected in both views
  int found = 0, found_all_markers = 0;
  int wrong_identity = 0;            // reported a tool that is not in the frame
  int wrong_tip = 0;                 // right tool, tip beyond wrong_tip_mm
  double marker_rms_mm = 0.0, marker_max_mm = 0.0;  // reported markers vs truth
  double tip_rms_mm = 0.0, tip_max_mm = 0.0;
  TimingSummary recognize, pose;
  double rate() const { return tool_frames_visible ? double(found) / tool_frames_visible : 0.0; }
  double rate_all_markers() const {
    return tool_frames_all_markers ? double(found_all_markers) / tool_frames_all_markers : 0.0;
  }
};

RecognitionProtocolResult RunRecognitionProtocol(const StereoRig& rig,
                                                 const std::vector<ToolDefinition>& tools,
                                                 const RecognitionProtocolOptions& options);

}  // namespace nir
