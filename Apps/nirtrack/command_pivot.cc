// nirtrack pivot: pivot calibration of recorded tool poses (docs/interfaces.md).
#include <fmt/format.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "Calibration/pivot_calibration.h"
#include "Calibration/pose_file.h"
#include "command_registry.h"

namespace {

struct PivotArguments {
  std::string input;
  std::string method = "aos";
  std::string tool;
  bool json = false;
  nir::PivotOptions options;
};

int RunPivot(const PivotArguments& args) {
  nir::PivotOptions options = args.options;
  options.method = nir::PivotMethodFromString(args.method);
  const nir::LoadedPoses poses = nir::LoadPoses(args.input, args.tool);
  const nir::PivotResult result = nir::CalibratePivot(poses.tracker_from_tool, options);
  std::vector<std::string> dropped;
  for (std::size_t i = 0; i < result.used.size(); ++i) {
    if (!result.used[i]) dropped.push_back(poses.labels[i]);
  }
  if (args.json) {
    nlohmann::json out = {
        {"method", nir::ToString(result.method)},
        {"tip", {result.tip_in_tool.x(), result.tip_in_tool.y(), result.tip_in_tool.z()}},
        {"pivot",
         {result.pivot_in_tracker.x(), result.pivot_in_tracker.y(), result.pivot_in_tracker.z()}},
        {"rms_mm", result.rms_mm},
        {"max_mm", result.max_mm},
        {"poses_given", result.poses_given},
        {"poses_used", result.poses_used},
        {"skipped_not_visible", poses.skipped_not_visible},
        {"rotation_range_deg", result.rotation_range_deg},
        {"weakest_spread_deg", result.weakest_spread_deg},
        {"outliers", dropped}};
    std::cout << out.dump() << "\n";
    return 0;
  }
  std::cout << fmt::format("method          {}\n", nir::ToString(result.method));
  std::cout << fmt::format("tip (tool)      {:.3f} {:.3f} {:.3f} mm\n", result.tip_in_tool.x(),
                           result.tip_in_tool.y(), result.tip_in_tool.z());
  std::cout << fmt::format("pivot (tracker) {:.3f} {:.3f} {:.3f} mm\n",
                           result.pivot_in_tracker.x(), result.pivot_in_tracker.y(),
                           result.pivot_in_tracker.z());
  std::cout << fmt::format("residual        RMS {:.3f} mm, max {:.3f} mm\n", result.rms_mm,
                           result.max_mm);
  std::cout << fmt::format("poses           {} used of {}", result.poses_used, result.poses_given);
  if (poses.skipped_not_visible > 0) {
    std::cout << fmt::format(" ({} frames skipped: tool not visible)", poses.skipped_not_visible);
  }
  std::cout << "\n";
  std::cout << fmt::format("rotation        range {:.1f} deg, weakest direction {:.1f} deg\n",
                           result.rotation_range_deg, result.weakest_spread_deg);
  if (!dropped.empty()) {
    std::cout << "outliers       ";
    for (const auto& label : dropped) std::cout << " " << label;
    std::cout << "\n";
  }
  return 0;
}

}  // namespace

NIR_REGISTER_COMMAND(pivot, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<PivotArguments>();
  app.description(
      "Pivot calibration: tip offset (tool frame) and pivot point (tracker frame) from poses of a "
      "tool rotated about its fixed tip");
  app.add_option("--input", args->input,
                 "Folder of 4x4 text matrices, CSV of 16 row-major values per line, tracking "
                 "JSON Lines (with --tool), or a PLUS sequence .igs.mha / .seq.mha (--tool NAME: "
                 "NAMEToTracker, or a transform name)")
      ->required();
  app.add_option("--method", args->method, "aos | two-step | sphere | ransac")
      ->capture_default_str()
      ->check(CLI::IsMember({"aos", "two-step", "sphere", "ransac"}));
  app.add_option("--tool", args->tool, "Tool name, for JSON Lines or PLUS sequence input");
  app.add_option("--min-poses", args->options.min_poses, "Fewest poses accepted")
      ->capture_default_str();
  app.add_option("--min-rotation", args->options.min_rotation_range_deg,
                 "Smallest accepted rotation range between two poses, degrees")
      ->capture_default_str();
  app.add_option("--ransac-threshold", args->options.ransac_inlier_threshold_mm,
                 "RANSAC inlier distance of a pose's tip to the pivot, mm")
      ->capture_default_str();
  app.add_option("--seed", args->options.ransac_seed, "RANSAC random seed")->capture_default_str();
  app.add_flag("--json", args->json, "Print one JSON object");
  return [args] { return RunPivot(*args); };
});
