// The paper's four experiments (Wang, Zhong & Zhu 2022, sec. 3) re-run on the
// simulator through the whole chain: rendered stereo images -> detection -> recognition -> pose, for
// every arm (pipeline x rig, evaluation_arm.h) on the same frames, against the renderer's exact truth.
//  1. recognition: two tools (two of A, B, C at random) placed at random facing the rig, with and without
//     four loose spheres; found tool-frames among visible ones, and wrong poses counted apart.
//  2. stability: the tool held still at random positions, fresh sensor noise every frame; RMS per axis
//     of the tip about its mean (tracker axes: X right, Y down, Z depth).
//  3. static accuracy: a coordinate-measuring machine moves the tool 5, 10, 15, 20 mm along the tracker
//     X axis at the paper's six positions; errors of the measured move lengths (Table 5).
//  4. dynamic accuracy: D16, D14, D24 between triangulated markers over random poses (Table 6).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "Evaluation/error_statistics.h"
#include "Evaluation/evaluation_arm.h"
#include "Simulation/scene.h"

namespace nir {

using EvaluationProgress = std::function<void(const std::string&)>;

struct ExperimentSetup {
  StereoRig true_rig;
  StereoRig calibrated_rig;
  SensorParameters sensor;
  RenderParameters render;
  std::uint64_t seed = 1;
  EvaluationProgress progress;
};

// ---- 1. recognition ----
struct RecognitionCounts {
  int tool_frames_visible = 0;     // truth: tool present with >= min_visible_markers in both views
  int tool_frames_all_markers = 0; // of those, all six markers in both views
  int found = 0;                   // visible, reported with the right identity, tip within 2 mm
  int found_all_markers = 0;
  int missed = 0;                  // visible, not reported
  int wrong = 0;                   // reported but wrong: identity or tip > 2 mm
  int wrong_identity = 0;          // reported a tool that is not in the frame
  int wrong_tip = 0;               // right tool, tip > 2 mm from truth
  double max_found_tip_error_mm = 0.0;      // largest tip error among the found
  std::vector<double> wrong_tip_errors_mm;  // tip errors of the wrong_tip cases
  // Calibrated rig: the rigid registration of its tracker frame to the true one applied before
  // comparing tips (identity for the true rig); see recognition_experiment.cc.
  double registration_rotation_deg = 0.0, registration_translation_mm = 0.0;
  double rate() const { return tool_frames_visible ? double(found) / tool_frames_visible : 0.0; }
};
struct RecognitionResult {
  int frames = 0;
  int loose_spheres = 0;
  std::vector<std::string> arms;          // arm keys
  std::vector<std::string> arm_labels;
  std::vector<RecognitionCounts> counts;  // per arm
};
// Runs both conditions (0 and 4 loose spheres), `frames` each.
std::vector<RecognitionResult> RunRecognitionExperiment(const ExperimentSetup& setup, int frames);

// ---- 2. stability ----
struct StabilityPosition {
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();  // true, tracker frame
  double distance_mm = 0.0;                       // tip from the rig centre
  int frames_tracked = 0;
  Eigen::Vector3d rms_mm = Eigen::Vector3d::Zero();  // per axis, about the mean
};
struct StabilityArm {
  std::string key, label;
  std::vector<StabilityPosition> positions;
  Eigen::Vector3d rms_mm = Eigen::Vector3d::Zero();  // sqrt(mean over positions of the variance)
  int frames_total = 0, frames_tracked = 0;
};
struct StabilityResult {
  int positions = 0, frames_per_position = 0;
  std::vector<StabilityArm> arms;
};
StabilityResult RunStabilityExperiment(const ExperimentSetup& setup, int positions, int frames_per_position);

// ---- 3. static accuracy ----
struct StaticPositionSpec {
  std::string name;       // e.g. "1.6 m, 300 mm right"
  double distance_mm = 0; // along the rig's viewing axis
  double right_mm = 0;    // horizontal offset (tracker X)
  double down_mm = 0;     // vertical offset (tracker Y)
};
std::vector<StaticPositionSpec> PaperStaticPositions();
struct StaticArm {
  std::string key, label;
  std::vector<double> steps_mm;                          // 5 10 15 20
  std::vector<ErrorStatistics> per_step;                 // errors of the measured move, per step
  std::vector<std::vector<ErrorStatistics>> per_position_step;  // [position][step]
  std::vector<ErrorStatistics> per_position;             // all steps pooled
  ErrorStatistics overall;
  int moves_missing = 0;                                 // a pose of the move not tracked
};
struct StaticResult {
  std::vector<StaticPositionSpec> positions;
  int trials_per_position = 0;
  std::vector<StaticArm> arms;
};
StaticResult RunStaticAccuracyExperiment(const ExperimentSetup& setup, int trials_per_position,
                                         std::vector<StaticPositionSpec> positions = PaperStaticPositions());

// ---- 4. dynamic accuracy ----
struct DynamicSample {
  double distance_mm = 0.0;                 // marker centroid from the rig centre
  std::optional<double> error_mm[3];        // D16, D14, D24: measured - true
};
struct DynamicArm {
  std::string key, label;
  std::vector<DynamicSample> samples;       // per pose
  ErrorStatistics per_distance[3];          // D16, D14, D24
  int poses_tracked = 0;
};
struct DynamicResult {
  int poses = 0;
  double true_mm[3] = {0, 0, 0};
  std::vector<DynamicArm> arms;
};
DynamicResult RunDynamicAccuracyExperiment(const ExperimentSetup& setup, int poses);

// JSON of each result (every figure, per arm and per position).
nlohmann::json ToJson(const RecognitionResult& result);
nlohmann::json ToJson(const StabilityResult& result);
nlohmann::json ToJson(const StaticResult& result);
nlohmann::json ToJson(const DynamicResult& result);

// A scene of the given tools and loose spheres, each replaying one pose per frame.
Scene MakeReplayScene(const ExperimentSetup& setup, const std::vector<ToolDefinition>& tools,
                      const std::vector<std::vector<Eigen::Isometry3d>>& tool_poses,
                      const std::vector<std::vector<Eigen::Vector3d>>& loose_positions,
                      std::uint64_t seed);

}  // namespace nir
