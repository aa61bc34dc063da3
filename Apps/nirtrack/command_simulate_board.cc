// nirtrack simulate-board: renders a calibration board sequence (stereo views of a planar checkerboard
// or ChArUco board spread through the rig's working volume) for `nirtrack calibrate`
// (docs/calibration.md). A separate subcommand because `simulate` renders marker scenes.
#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "Calibration/calibration_target.h"
#include "Simulation/simulated_target.h"
#include "Simulation/checkerboard_sequence.h"
#include "command_registry.h"

namespace {

namespace fs = std::filesystem;

struct SimulateBoardArguments {
  std::string out;
  std::string board = "checkerboard:9x6:50";
  std::string rig;
  int views = 20;
  int single_views = 0;
  int partial_views = 0;
  std::uint64_t seed = 1;
  double min_depth_mm = 1200.0;
  double max_depth_mm = 1800.0;
  double max_tilt_deg = 45.0;
  bool overwrite = false;
  bool json = false;
};

int RunSimulateBoard(const SimulateBoardArguments& args) {
  const nir::CalibrationTarget target = nir::ParseCalibrationTarget(args.board);
  if (args.views < 1) throw std::invalid_argument("--views must be at least 1");
  if (args.single_views < 0) throw std::invalid_argument("--single-views must not be negative");
  if (args.partial_views < 0) throw std::invalid_argument("--partial-views must not be negative");
  const fs::path out(args.out);
  if (fs::exists(out / "left") || fs::exists(out / "right")) {
    if (!args.overwrite) {
      throw std::runtime_error(args.out + " already holds a sequence (use --overwrite to replace it)");
    }
    for (const char* name : {"left", "right", "truth.jsonl", "timestamps.csv", "rig.yml", "board.json"})
      fs::remove_all(out / name);
  }
  const nir::StereoRig rig = args.rig.empty() ? nir::PaperRig() : nir::LoadRig(args.rig);
  nir::BoardSequenceOptions options;
  options.board = nir::SimulatedBoardFor(target);
  options.views = args.views;
  options.single_camera_views = args.single_views;
  options.partial_views = args.partial_views;
  options.seed = args.seed;
  options.min_depth_mm = args.min_depth_mm;
  options.max_depth_mm = args.max_depth_mm;
  options.max_tilt_deg = args.max_tilt_deg;
  options.min_tilt_deg = std::min(options.min_tilt_deg, args.max_tilt_deg);
  auto logger = spdlog::get("simulate-board");
  if (!logger) logger = spdlog::stderr_color_mt("simulate-board");
  logger->info(
      "rendering {} stereo views (+{} per camera alone, +{} partly outside the images) of {} at "
      "{:.0f}-{:.0f} mm",
      args.views, args.single_views, args.partial_views, target.ToString(), args.min_depth_mm,
      args.max_depth_mm);
  const auto poses = nir::WriteBoardSequence(rig, options, args.out);
  if (args.json) {
    nlohmann::json depths = nlohmann::json::array();
    for (const auto& pose : poses) depths.push_back(pose.translation().z());
    std::cout << nlohmann::json{{"out", args.out},
                                {"board", target.ToString()},
                                {"views", poses.size()},
                                {"seed", args.seed},
                                {"board_origin_depths_mm", depths}}
                     .dump()
              << "\n";
  } else {
    std::cout << fmt::format("wrote {} stereo views of {} to {}\n", poses.size(), target.ToString(),
                             args.out);
  }
  return 0;
}

nir::app::CommandRegistrar simulate_board_registrar(
    "simulate-board", [](CLI::App& app) -> std::function<int()> {
      auto args = std::make_shared<SimulateBoardArguments>();
      app.description(
          "Render a calibration board sequence (checkerboard or ChArUco; true rig, board poses "
          "through the working volume) for `nirtrack calibrate`");
      app.add_option("--out", args->out, "Sequence folder to write")->required();
      app.add_option("--board", args->board,
                     "checkerboard:COLSxROWS:SQUARE_MM (inner corners) or "
                     "charuco:SQUARESXxSQUARESY:SQUARE_MM:MARKER_MM[:DICT] (squares)")
          ->capture_default_str();
      app.add_option("--rig", args->rig, "Rig file (default: the paper's rig)");
      app.add_option("--views", args->views, "Number of stereo views")->capture_default_str();
      app.add_option("--single-views", args->single_views,
                     "Extra views per camera with the board in that camera only (reach the image "
                     "outside the stereo overlap)")
          ->capture_default_str();
      app.add_option("--partial-views", args->partial_views,
                     "Extra stereo views with part of the board outside the images (40-80 % of the "
                     "corners inside both; for ChArUco boards)")
          ->capture_default_str();
      app.add_option("--seed", args->seed, "Random seed (poses and noise)")->capture_default_str();
      app.add_option("--min-depth", args->min_depth_mm, "Nearest board depth, mm")
          ->capture_default_str();
      app.add_option("--max-depth", args->max_depth_mm, "Farthest board depth, mm")
          ->capture_default_str();
      app.add_option("--max-tilt", args->max_tilt_deg, "Largest board tilt, degrees")
          ->capture_default_str();
      app.add_flag("--overwrite", args->overwrite, "Replace an existing sequence");
      app.add_flag("--json", args->json, "Print a JSON summary");
      return [args] { return RunSimulateBoard(*args); };
    });

}  // namespace
