// nirtrack pivot: pivot (and optionally spin) calibration of recorded tool poses
// (docs/interfaces.md, docs/calibration.md). Outcome codes and error definitions follow SlicerIGT's
// Pivot Calibration module (PivotCalibration/Logic/vtkSlicerPivotCalibrationLogic.cxx) and IGSIO
// (IGSIOCalibration/vtkIGSIOPivotCalibrationAlgo.cxx, vtkIGSIOSpinCalibrationAlgo.cxx).
#include <fmt/format.h>

#include <iostream>
#include <stdexcept>
#include <nlohmann/json.hpp>

#include "Calibration/axis_pivot_calibration.h"
#include "Calibration/pivot_calibration.h"
#include "Calibration/pose_file.h"
#include "Calibration/pose_input_filter.h"
#include "Calibration/spin_calibration.h"
#include "command_registry.h"

namespace {

struct PivotArguments {
  std::string input;
  std::string method = "aos";
  std::string tool;
  bool json = false;
  nir::PivotOptions options;
  // IGSIO's input filter; 0 keeps every pose (SlicerIGT uses 3 mm and 5 deg).
  double min_step_mm = 0.0;
  double min_step_deg = 0.0;
  std::string spin_input;
  nir::SpinOptions spin_options;
  bool flip = false;
  int dof = 6;
};

std::vector<Eigen::Isometry3d> KeepOnly(const std::vector<Eigen::Isometry3d>& poses,
                                        const std::vector<bool>& kept, std::vector<std::string>& labels) {
  std::vector<Eigen::Isometry3d> out;
  std::vector<std::string> out_labels;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (!kept[i]) continue;
    out.push_back(poses[i]);
    out_labels.push_back(labels[i]);
  }
  labels = std::move(out_labels);
  return out;
}

nlohmann::json RowMajor(const Eigen::Isometry3d& transform) {
  nlohmann::json values = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) values.push_back(transform.matrix()(r, c));
  return values;
}

int Refuse(const PivotArguments& args, const std::string& step,
           const nir::PivotCalibrationError& e) {
  if (args.json) {
    std::cout << nlohmann::json{{"outcome", nir::ToString(e.outcome())},
                                {"step", step},
                                {"message", e.what()}}
                     .dump()
              << "\n";
  }
  std::cerr << fmt::format("nirtrack pivot: {} refused ({}): {}\n", step,
                           nir::ToString(e.outcome()), e.what());
  return 1;
}

// Poses read from a file, those IGSIO's input filter kept, and how many it skipped as too close to
// the last kept one.
struct FilteredPoses {
  std::vector<Eigen::Isometry3d> tracker_from_tool;  // kept
  std::vector<std::string> labels;                   // of the kept
  int skipped_not_visible = 0;                       // JSON Lines: frames where the tool was not visible
  int skipped_close = 0;
};

FilteredPoses LoadFilteredPoses(const std::string& path, const std::string& tool,
                                const nir::PoseInputFilterOptions& filter) {
  const nir::LoadedPoses loaded = nir::LoadPoses(path, tool);
  FilteredPoses poses;
  poses.labels = loaded.labels;
  poses.skipped_not_visible = loaded.skipped_not_visible;
  const std::vector<bool> kept = nir::FilterPoses(loaded.tracker_from_tool, filter);
  poses.tracker_from_tool = KeepOnly(loaded.tracker_from_tool, kept, poses.labels);
  poses.skipped_close = static_cast<int>(loaded.tracker_from_tool.size() - poses.tracker_from_tool.size());
  return poses;
}

// The spin calibration of --spin's poses about the pivot's tip, the shaft direction in the tool
// frame set from its (optionally flipped) tip frame. Throws PivotCalibrationError when refused.
nir::SpinResult CalibrateSpinPoses(const FilteredPoses& spin_poses, const PivotArguments& args,
                                   const Eigen::Vector3d& tip_in_tool) {
  nir::SpinResult spin = nir::CalibrateSpin(spin_poses.tracker_from_tool, args.spin_options, tip_in_tool);
  if (args.flip) spin.tool_from_tip = nir::FlipShaftDirection(spin.tool_from_tip);
  spin.shaft_in_tool = spin.tool_from_tip.linear() * Eigen::Vector3d(0.0, 0.0, -1.0);
  return spin;
}

// The calibration's outcome, whichever way it is printed.
struct PivotOutcome {
  nir::PivotResult result;
  std::optional<nir::SpinResult> spin;
  Eigen::Isometry3d tool_from_tip = Eigen::Isometry3d::Identity();
  std::vector<std::string> outliers;  // labels of the poses the pivot dropped
  int skipped_not_visible = 0, skipped_close = 0, spin_skipped_close = 0;
};

void PrintPivotJson(const PivotOutcome& o, const PivotArguments& args) {
  const nir::PivotResult& result = o.result;
  nlohmann::json out = {
      {"outcome", nir::ToString(nir::CalibrationOutcome::kSuccess)},
      {"method", nir::ToString(result.method)},
      {"tip", {result.tip_in_tool.x(), result.tip_in_tool.y(), result.tip_in_tool.z()}},
      {"pivot",
       {result.pivot_in_tracker.x(), result.pivot_in_tracker.y(), result.pivot_in_tracker.z()}},
      {"rms_mm", result.rms_mm},
      {"rms_coordinate_mm", result.rms_coordinate_mm},
      {"rms_distance_mm", result.rms_distance_mm},
      {"mean_distance_mm", result.mean_distance_mm},
      {"max_mm", result.max_mm},
      {"poses_given", result.poses_given},
      {"poses_used", result.poses_used},
      {"skipped_not_visible", o.skipped_not_visible},
      {"skipped_close", o.skipped_close},
      {"rotation_range_deg", result.rotation_range_deg},
      {"orientation_difference_deg", result.orientation_difference_deg},
      {"weakest_spread_deg", result.weakest_spread_deg},
      {"outliers", o.outliers},
      {"tool_from_tip", RowMajor(o.tool_from_tip)}};
  if (o.spin) {
    const nir::SpinResult& spin = *o.spin;
    out["spin"] = {{"shaft", {spin.shaft_in_tool.x(), spin.shaft_in_tool.y(), spin.shaft_in_tool.z()}},
                   {"error", spin.error},
                   {"error_deg", spin.error_deg},
                   {"poses_used", spin.poses_used},
                   {"skipped_close", o.spin_skipped_close},
                   {"orientation_difference_deg", spin.orientation_difference_deg},
                   {"flipped_by_auto_orient", spin.flipped_by_auto_orient},
                   {"flipped_by_request", args.flip}};
  }
  std::cout << out.dump() << "\n";
}

void PrintPivotText(const PivotOutcome& o, const PivotArguments& args) {
  const nir::PivotResult& result = o.result;
  std::cout << fmt::format("method          {}\n", nir::ToString(result.method));
  std::cout << fmt::format("tip (tool)      {:.3f} {:.3f} {:.3f} mm\n", result.tip_in_tool.x(),
                           result.tip_in_tool.y(), result.tip_in_tool.z());
  std::cout << fmt::format("pivot (tracker) {:.3f} {:.3f} {:.3f} mm\n",
                           result.pivot_in_tracker.x(), result.pivot_in_tracker.y(),
                           result.pivot_in_tracker.z());
  std::cout << fmt::format("error           RMS over 3N coordinates {:.3f} mm "
                           "(scikit-surgerycalibration)\n",
                           result.rms_coordinate_mm);
  std::cout << fmt::format("                RMS tip-to-pivot distance {:.3f} mm, max {:.3f} mm\n",
                           result.rms_distance_mm, result.max_mm);
  std::cout << fmt::format("                mean tip-to-pivot distance {:.3f} mm (SlicerIGT)\n",
                           result.mean_distance_mm);
  std::cout << fmt::format("poses           {} used of {}", result.poses_used, result.poses_given);
  if (o.skipped_not_visible > 0) {
    std::cout << fmt::format(" ({} frames skipped: tool not visible)", o.skipped_not_visible);
  }
  if (o.skipped_close > 0) {
    std::cout << fmt::format(" ({} skipped: within {} mm or {} deg of the last kept)",
                             o.skipped_close, args.min_step_mm, args.min_step_deg);
  }
  std::cout << "\n";
  std::cout << fmt::format(
      "rotation        range {:.1f} deg, {:.1f} deg from the first pose, weakest direction "
      "{:.1f} deg\n",
      result.rotation_range_deg, result.orientation_difference_deg, result.weakest_spread_deg);
  if (!o.outliers.empty()) {
    std::cout << "outliers       ";
    for (const auto& label : o.outliers) std::cout << " " << label;
    std::cout << "\n";
  }
  if (o.spin) {
    std::cout << fmt::format("shaft (tool)    {:.5f} {:.5f} {:.5f} (tip frame -Z), spin error "
                             "{:.5f} ({:.3f} deg), {} poses\n",
                             o.spin->shaft_in_tool.x(), o.spin->shaft_in_tool.y(),
                             o.spin->shaft_in_tool.z(), o.spin->error, o.spin->error_deg,
                             o.spin->poses_used);
  }
  std::cout << "tool_from_tip  ";
  for (int r = 0; r < 3; ++r) {
    std::cout << fmt::format(" [{:.5f} {:.5f} {:.5f} {:.3f}]", o.tool_from_tip.matrix()(r, 0),
                             o.tool_from_tip.matrix()(r, 1), o.tool_from_tip.matrix()(r, 2),
                             o.tool_from_tip.matrix()(r, 3));
  }
  std::cout << "\n";
}

int RunPivot(const PivotArguments& args) {
  nir::PivotOptions options = args.options;
  options.method = nir::PivotMethodFromString(args.method);
  if (args.dof == 5 && (options.method != nir::PivotMethod::kAlgebraicOneStep || !args.spin_input.empty()))
    throw std::invalid_argument("--dof 5 takes the one-step method (aos) and no --spin: the tool's roll is unknown");
  const FilteredPoses poses = LoadFilteredPoses(args.input, args.tool, {args.min_step_mm, args.min_step_deg});
  PivotOutcome o;
  o.skipped_not_visible = poses.skipped_not_visible;
  o.skipped_close = poses.skipped_close;
  try {
    o.result = args.dof == 5 ? nir::CalibrateAxisPivot(poses.tracker_from_tool, options)
                             : nir::CalibratePivot(poses.tracker_from_tool, options);
  } catch (const nir::PivotCalibrationError& e) {
    return Refuse(args, "pivot", e);
  }
  if (!args.spin_input.empty()) {
    const FilteredPoses spin_poses = LoadFilteredPoses(args.spin_input, args.tool, {0.0, args.min_step_deg});
    o.spin_skipped_close = spin_poses.skipped_close;
    try {
      o.spin = CalibrateSpinPoses(spin_poses, args, o.result.tip_in_tool);
    } catch (const nir::PivotCalibrationError& e) {
      return Refuse(args, "spin", e);
    }
  }
  // tool_from_tip: the spin's orientation when there is one, identity otherwise.
  if (o.spin) o.tool_from_tip = o.spin->tool_from_tip;
  o.tool_from_tip.translation() = o.result.tip_in_tool;
  for (std::size_t i = 0; i < o.result.used.size(); ++i) {
    if (!o.result.used[i]) o.outliers.push_back(poses.labels[i]);
  }
  if (args.json) PrintPivotJson(o, args);
  else PrintPivotText(o, args);
  return 0;
}

}  // namespace

NIR_REGISTER_COMMAND(pivot, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<PivotArguments>();
  app.description(
      "Pivot calibration: tip offset (tool frame) and pivot point (tracker frame) from poses of a "
      "tool rotated about its fixed tip; with --spin, the shaft direction from poses of the tool "
      "spun about its shaft");
  app.add_option("--input", args->input,
                 "Folder of 4x4 text matrices, CSV of 16 row-major values per line, tracking "
                 "JSON Lines (with --tool), or a PLUS sequence .igs.mha / .seq.mha (--tool NAME: "
                 "NAMEToTracker, or a transform name)")
      ->required();
  app.add_option("--method", args->method, "aos | two-step | sphere | ransac | 3sigma")
      ->capture_default_str()
      ->check(CLI::IsMember({"aos", "two-step", "sphere", "ransac", "3sigma"}));
  app.add_option("--tool", args->tool, "Tool name, for JSON Lines or PLUS sequence input");
  app.add_option("--min-poses", args->options.min_poses, "Fewest poses accepted")
      ->capture_default_str();
  app.add_option("--min-rotation", args->options.min_orientation_difference_deg,
                 "Smallest accepted largest rotation of a pose from the first, degrees (IGSIO's "
                 "NOT_ENOUGH_VARIATION test)")
      ->capture_default_str();
  app.add_option("--ransac-threshold", args->options.ransac_inlier_threshold_mm,
                 "RANSAC inlier distance of a pose's tip to the pivot, mm")
      ->capture_default_str();
  app.add_option("--seed", args->options.ransac_seed, "RANSAC random seed")->capture_default_str();
  app.add_option("--max-error", args->options.max_error_mm,
                 "Refuse a mean tip-to-pivot distance above this, mm (negative: no limit)")
      ->capture_default_str();
  app.add_option("--min-step-mm", args->min_step_mm,
                 "Skip a pose that moved less than this from the last kept one, mm (SlicerIGT: 3)")
      ->capture_default_str();
  app.add_option("--min-step-deg", args->min_step_deg,
                 "Skip a pose that turned less than this from the last kept one, degrees "
                 "(SlicerIGT: 5; also applied to --spin)")
      ->capture_default_str();
  app.add_option("--spin", args->spin_input,
                 "Poses of the tool spun about its shaft (same formats as --input): orients the tip "
                 "frame along the shaft");
  app.add_flag("--snap", args->spin_options.snap_rotation,
               "Snap the shaft to the nearest tool axis");
  app.add_option("--max-spin-error", args->spin_options.max_error,
                 "Refuse a spin error above this (negative: no limit; SlicerIGT's target: 0.01)")
      ->capture_default_str();
  app.add_flag("--flip", args->flip, "Reverse the shaft direction found by the spin");
  app.add_option("--dof", args->dof,
                 "5 for a 5-DOF tool (markers on one axis): the tip is sought on the tool's Z axis")
      ->check(CLI::IsMember({5, 6}))
      ->capture_default_str();
  app.add_flag("--json", args->json, "Print one JSON object");
  return [args] { return RunPivot(*args); };
});
