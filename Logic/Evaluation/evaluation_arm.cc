// Pipelines of the evaluation (see evaluation_arm.h).
#include "Evaluation/evaluation_arm.h"

#include <chrono>
#include <stdexcept>

#include "Evaluation/plain_centroid_detector.h"

namespace nir {

PipelineSpec PipelineByName(const std::string& name) {
  if (name == "default")
    return {name, "default detector + default recognizer + rigid fit of all markers"};
  if (name == "paper")
    return {name, "paper: Canny/ellipse centres, 2D recognition, closed-form triangulation, eq. 18-21"};
  if (name == "centroid")
    return {name, "plain background-subtracted centroid + default recognizer + rigid fit"};
  throw std::invalid_argument("unknown pipeline '" + name + "' (expected default, paper or centroid)");
}

EvaluationArm::EvaluationArm(const std::string& pipeline, std::string rig_label, const StereoRig& rig,
                             const std::vector<ToolDefinition>& tools)
    : pipeline_(PipelineByName(pipeline)), rig_label_(std::move(rig_label)) {
  FrameProcessorOptions options;
  if (pipeline == "paper") {
    options.detector = "paper";
    options.recognizer = "paper";
    options.pose.method = PoseMethod::kPaperFrame;
    detector_ = MakeMarkerDetector("paper");
  } else if (pipeline == "centroid") {
    detector_ = MakePlainCentroidDetector();
  } else {
    detector_ = MakeMarkerDetector("default");
  }
  processor_ = std::make_unique<FrameProcessor>(rig, tools, options);
}

TrackedFrame EvaluationArm::Track(const StereoFrame& frame) {
  const auto start = std::chrono::steady_clock::now();
  const StereoRig& rig = processor_->rig();
  const ViewDetections left = detector_->Detect(frame.left, rig.left);
  const ViewDetections right = detector_->Detect(frame.right, rig.right);
  TrackedFrame tracked =
      processor_->ProcessDetections(left, right, frame.name, frame.timestamp()).tracked;
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return tracked;
}

std::vector<EvaluationArm> MakeArms(const std::vector<std::string>& pipelines, const StereoRig& true_rig,
                                    const StereoRig& calibrated_rig,
                                    const std::vector<ToolDefinition>& tools) {
  std::vector<EvaluationArm> arms;
  for (const auto& pipeline : pipelines) {
    arms.emplace_back(pipeline, "true", true_rig, tools);
    arms.emplace_back(pipeline, "calibrated", calibrated_rig, tools);
  }
  return arms;
}

}  // namespace nir
