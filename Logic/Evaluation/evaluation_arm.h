// One arm of the evaluation: a pipeline (detector, recognizer, pose method) run with one rig (the true
// rig or the calibrated one) on rendered frames. Every arm of an experiment sees the same frames.
//  - "default": default blob detector, default recognizer (epipolar candidates, rigid-fit hypotheses),
//    least-squares rigid fit of all markers.
//  - "paper": the paper's Canny + ellipse detector (sec. 2.3), its recognizer with closed-form
//    triangulation (sec. 2.4-2.5, eq. 14-17) and its tool frame from A1, A2, A4 (eq. 18-21).
//  - "centroid": the stability baseline, a plain background-subtracted grey-level centroid
//    (plain_centroid_detector.h) with the default recognizer and rigid fit.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "Detection/marker_detector.h"
#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Geometry/tool_pose.h"
#include "Sequence/stereo_frame.h"
#include "Tracking/frame_processor.h"

namespace nir {

struct PipelineSpec {
  std::string name;         // "default", "paper", "centroid"
  std::string description;  // one line for the report
};
// Throws std::invalid_argument for an unknown name.
PipelineSpec PipelineByName(const std::string& name);

class EvaluationArm {
 public:
  EvaluationArm(const std::string& pipeline, std::string rig_label, const StereoRig& rig,
                const std::vector<ToolDefinition>& tools);
  TrackedFrame Track(const StereoFrame& frame);

  const std::string& pipeline() const { return pipeline_.name; }
  const std::string& rig_label() const { return rig_label_; }
  std::string label() const { return pipeline_.name + " / " + rig_label_ + " rig"; }
  std::string key() const { return pipeline_.name + "_" + rig_label_; }  // report.json keys
  double seconds() const { return seconds_; }                             // spent in Track

 private:
  PipelineSpec pipeline_;
  std::string rig_label_;
  std::unique_ptr<MarkerDetector> detector_;
  std::unique_ptr<FrameProcessor> processor_;
  double seconds_ = 0.0;
};

// Arms for every pipeline x rig, in that order (pipelines outer).
std::vector<EvaluationArm> MakeArms(const std::vector<std::string>& pipelines, const StereoRig& true_rig,
                                    const StereoRig& calibrated_rig,
                                    const std::vector<ToolDefinition>& tools);

}  // namespace nir
