// `nirtrack eval`: the paper's four experiments (experiments.h) with the default and the paper's
// pipelines, each with the true rig and with a rig calibrated from rendered checkerboards (calibrated
// once per run, calibrated_rig.h), and the report: report.md (tables, the paper's figure beside ours,
// the targets), report.json (every figure) and PNG charts.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "Evaluation/calibrated_rig.h"
#include "Evaluation/experiments.h"

namespace nir {

struct EvaluationOptions {
  bool recognition = true, stability = true, static_accuracy = true, dynamic = true;
  std::uint64_t seed = 1;
  bool quick = false;             // a reduced run (CI): a few frames per experiment
  std::optional<int> frames;      // recognition frames per condition, stability frames per position,
                                  // dynamic poses (overrides the full or quick defaults)
  EvaluationProgress progress;
};
// "recognition", "stability", "static", "dynamic" or "all"; throws std::invalid_argument otherwise.
void SelectExperiment(const std::string& name, EvaluationOptions& options);

// Frame counts the options imply.
struct EvaluationSizes {
  int recognition_frames = 500;  // 2 tools each: 1000 tool-frames, enough to resolve 99.9 %
  int stability_positions = 8, stability_frames = 100;
  int static_trials = 8;
  int dynamic_poses = 100;
  int calibration_views = 20;
};
EvaluationSizes SizesFor(const EvaluationOptions& options);

struct EvaluationReport {
  EvaluationOptions options;
  EvaluationSizes sizes;
  ExperimentSetup setup;
  CalibratedRig calibration;
  std::vector<RecognitionResult> recognition;  // empty if not run
  std::optional<StabilityResult> stability;
  std::optional<StaticResult> static_accuracy;
  std::optional<DynamicResult> dynamic;
  double seconds = 0.0;
  nlohmann::json seconds_per_experiment = nlohmann::json::object();
};

EvaluationReport RunEvaluation(const EvaluationOptions& options);

nlohmann::json ToJson(const EvaluationReport& report);
std::string ReportMarkdown(const EvaluationReport& report, const std::string& command_line);
// Writes report.md, report.json and the PNG charts into `folder` (created); returns the files written.
std::vector<std::string> WriteReport(const EvaluationReport& report, const std::string& folder,
                                     const std::string& command_line);

}  // namespace nir
