// nirtrack eval: the paper's experiments reproduced on the simulator, side by side with the paper's
// figures (Logic/Evaluation/evaluation.h, docs/accuracy.md).
#include <fmt/format.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "Evaluation/evaluation.h"
#include "command_registry.h"

namespace {

struct EvalArguments {
  std::string experiment = "all";
  std::string out;
  int frames = 0;
  std::uint64_t seed = 1;
  bool quick = false;
  bool json = false;
  bool quiet = false;
};

int RunEval(const EvalArguments& args) {
  nir::EvaluationOptions options;
  nir::SelectExperiment(args.experiment, options);
  options.seed = args.seed;
  options.quick = args.quick;
  if (args.frames != 0) options.frames = args.frames;
  if (!args.quiet) options.progress = [](const std::string& message) { std::cerr << message << "\n"; };
  std::string command = "nirtrack eval --experiment " + args.experiment + " --out " + args.out;
  if (args.frames) command += " --frames " + std::to_string(args.frames);
  if (args.seed != 1) command += " --seed " + std::to_string(args.seed);
  if (args.quick) command += " --quick";
  const nir::EvaluationReport report = nir::RunEvaluation(options);
  const std::vector<std::string> files = nir::WriteReport(report, args.out, command);
  if (args.json) {
    std::cout << nir::ToJson(report).dump() << "\n";
  } else {
    for (const auto& file : files) std::cout << file << "\n";
  }
  return 0;
}

}  // namespace

NIR_REGISTER_COMMAND(eval, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<EvalArguments>();
  app.description(
      "Re-runs the paper's experiments (recognition, stability, static and dynamic accuracy) on the "
      "simulator with the default and the paper's pipelines, true and calibrated rigs; writes "
      "report.md, report.json and PNG charts");
  app.add_option("--experiment", args->experiment, "recognition | stability | static | dynamic | all")
      ->capture_default_str()
      ->check(CLI::IsMember({"recognition", "stability", "static", "dynamic", "all"}));
  app.add_option("--out", args->out, "Folder for report.md, report.json and the charts")->required();
  app.add_option("--frames", args->frames,
                 "Recognition frames per condition, stability frames per position, dynamic poses "
                 "(default 500 / 100 / 100; quick 12 / 12 / 16)")
      ->check(CLI::Range(2, 100000));
  app.add_option("--seed", args->seed, "Seed of every random placement and of the noise")->capture_default_str();
  app.add_flag("--quick", args->quick, "Reduced run (a few frames per experiment), for CI");
  app.add_flag("--json", args->json, "Print report.json's content on stdout instead of the file list");
  app.add_flag("--quiet", args->quiet, "No progress messages on stderr");
  return [args] { return RunEval(*args); };
});
