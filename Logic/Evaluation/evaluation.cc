// Runs the selected experiments (see evaluation.h).
#include "Evaluation/evaluation.h"

#include <chrono>
#include <stdexcept>

#include "Simulation/scene.h"

namespace nir {
namespace {
double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}
}  // namespace

void SelectExperiment(const std::string& name, EvaluationOptions& o) {
  if (name == "all") {
    o.recognition = o.stability = o.static_accuracy = o.dynamic = true;
    return;
  }
  o.recognition = name == "recognition";
  o.stability = name == "stability";
  o.static_accuracy = name == "static";
  o.dynamic = name == "dynamic";
  if (!o.recognition && !o.stability && !o.static_accuracy && !o.dynamic)
    throw std::invalid_argument("--experiment: unknown experiment '" + name +
                                "' (expected recognition, stability, static, dynamic or all)");
}

EvaluationSizes SizesFor(const EvaluationOptions& options) {
  EvaluationSizes s;
  if (options.quick) {
    s.recognition_frames = 12;
    s.stability_positions = 3;
    s.stability_frames = 12;
    s.static_trials = 1;
    s.dynamic_poses = 16;
    s.calibration_views = 12;
  }
  if (options.frames) {
    if (*options.frames < 2) throw std::invalid_argument("--frames: must be at least 2");
    s.recognition_frames = s.stability_frames = s.dynamic_poses = *options.frames;
  }
  return s;
}

EvaluationReport RunEvaluation(const EvaluationOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  EvaluationReport report;
  report.options = options;
  report.sizes = SizesFor(options);
  const Scene defaults = DefaultScene();
  ExperimentSetup& setup = report.setup;
  setup.true_rig = PaperRig();
  setup.sensor = defaults.sensor;
  setup.render = defaults.render;
  setup.seed = options.seed;
  setup.progress = options.progress;

  RigCalibrationOptions calibration;
  calibration.views = report.sizes.calibration_views;
  calibration.seed = MixSeed(options.seed, 11);
  calibration.sensor = setup.sensor;
  if (options.progress) options.progress("calibrating the rig from rendered checkerboards");
  report.calibration = CalibrateRenderedRig(setup.true_rig, calibration, options.progress);
  setup.calibrated_rig = report.calibration.calibration.rig;

  auto timed = [&](const char* name, auto&& run) {
    const auto t = std::chrono::steady_clock::now();
    run();
    report.seconds_per_experiment[name] = SecondsSince(t);
  };
  if (options.recognition)
    timed("recognition", [&] { report.recognition = RunRecognitionExperiment(setup, report.sizes.recognition_frames); });
  if (options.stability)
    timed("stability", [&] {
      report.stability = RunStabilityExperiment(setup, report.sizes.stability_positions, report.sizes.stability_frames);
    });
  if (options.static_accuracy)
    timed("static", [&] { report.static_accuracy = RunStaticAccuracyExperiment(setup, report.sizes.static_trials); });
  if (options.dynamic)
    timed("dynamic", [&] { report.dynamic = RunDynamicAccuracyExperiment(setup, report.sizes.dynamic_poses); });
  report.seconds = SecondsSince(start);
  return report;
}

}  // namespace nir
