// nirtrack tools --learn (tools_learn.h): frames from the source flags (OpenRun, as serve), the
// markers no known tool explains (the tracker's stray markers) offered to the learner with progress
// lines on stderr (and JSON Lines on stdout with --json), until the target uncertainty, the time
// limit, the frame limit or the source's end; then optionally the pivot for the tip (the learned tool
// tracked in the pivot frames, Calibration/tool_learning.h PivotTip), the tool file, and the
// ambiguity check against the known tools (tool_symmetry.h).
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "Calibration/tool_learning.h"
#include "Calibration/tool_learning_session.h"
#include "Geometry/tool_symmetry.h"
#include "Session/run_setup.h"
#include "tools_learn.h"

namespace nirtrack {
namespace {

void PrintProgress(const nir::ToolLearningProgress& p, bool json) {
  std::cerr << fmt::format("learn: frame {}, {} markers seen, {} views of {} markers{}, rotation {:.1f} deg, "
                           "uncertainty {:.4f} mm\n",
                           p.frames, p.markers_seen, p.views, p.marker_count,
                           p.non_rigid ? fmt::format(" ({} not rigid)", p.non_rigid) : "", p.rotation_spread_deg,
                           p.uncertainty_mm);
  if (json)
    std::cout << nlohmann::json{{"progress",
                                 {{"frames", p.frames}, {"markers_seen", p.markers_seen}, {"marker_count", p.marker_count},
                                  {"views", p.views}, {"non_rigid", p.non_rigid}, {"dof", p.dof},
                                  {"rotation_spread_deg", p.rotation_spread_deg}, {"uncertainty_mm", p.uncertainty_mm}}}}
                     .dump()
              << std::endl;
}

nir::RunRequest SourceRequest(const LearnArguments& args, const std::string& input, const std::string& scene) {
  nir::RunRequest request;
  request.input = input;
  request.cameras = nir::ParseCameraPair(args.cameras);
  request.scene = scene;
  request.rig = args.rig;
  request.rate_hz = args.cameras.empty() ? 0.0 : 60.0;
  // Known tools: those given, else the tracker's standard set (never a sequence's or scene's own,
  // which would hold the tool being learned).
  request.tools = args.known.empty() ? std::vector<std::string>{std::string(NIR_RESOURCES_DIR) + "/Tools"} : args.known;
  return request;
}

struct Collected {
  int frames = 0;
  std::string stopped = "the source ended";
};

// Offers every frame's stray markers until a stopping rule holds.
Collected CollectViews(nir::RunSetup& run, nir::ToolLearner& learner, const LearnArguments& args) {
  nir::FrameProcessor processor(run.rig, run.tools, run.processor);
  processor.SetWholeImageDetection(true);  // the new tool's markers lie outside tracking mode's windows
  const std::vector<Eigen::Vector3d> cameras = {Eigen::Vector3d::Zero(), run.rig.left_from_right().translation()};
  std::optional<double> first_time;
  Collected c;
  while (auto frame = run.source->Next()) {
    if (!first_time) first_time = frame->timestamp();
    learner.Add(processor.Process(*frame).tracked.stray_markers, cameras);
    ++c.frames;
    if (c.frames % 30 == 0) {
      PrintProgress(learner.Progress(), args.json);
      if (learner.Done()) {
        c.stopped = fmt::format("the target uncertainty {:.4f} mm was reached", args.target_uncertainty_mm);
        break;
      }
    }
    if (args.max_frames > 0 && c.frames >= args.max_frames) {
      c.stopped = fmt::format("the frame limit {} was reached", args.max_frames);
      break;
    }
    if (args.time_limit_s > 0.0 && frame->timestamp() - *first_time >= args.time_limit_s) {
      c.stopped = fmt::format("the time limit {:.0f} s was reached", args.time_limit_s);
      break;
    }
  }
  return c;
}

// The learned tool's poses in the pivot frames (the same source continued, or another), then the
// tip. Returns the refusal, empty when the tip was set.
std::string PivotForTip(nir::RunSetup& run, const LearnArguments& args, nir::ToolDefinition* tool, nlohmann::json* summary) {
  nir::RunSetup other;
  nir::FrameSource* source = run.source.get();
  if (!args.pivot_input.empty() || !args.pivot_scene.empty()) {
    nir::RunRequest request = SourceRequest(args, args.pivot_input, args.pivot_scene);
    request.cameras.clear();  // the pivot frames come from the sequence or scene, not the cameras
    request.rate_hz = 0.0;
    other = nir::OpenRun(request);
    source = other.source.get();
  } else {
    std::cerr << "learn: pivot the tool about its tip now\n";
  }
  std::vector<nir::ToolDefinition> tools = run.tools;
  tools.push_back(*tool);
  nir::FrameProcessor processor(run.rig, tools, run.processor);
  std::vector<Eigen::Isometry3d> poses;
  std::optional<double> first_time;
  int frames = 0;
  while (auto frame = source->Next()) {
    if (!first_time) first_time = frame->timestamp();
    const nir::ToolPose pose = processor.Process(*frame).tracked.tools.back();
    if (pose.visible) poses.push_back(pose.tracker_from_tool);
    ++frames;
    if (args.pivot_time_s > 0.0 && frame->timestamp() - *first_time >= args.pivot_time_s) break;
  }
  try {
    const nir::PivotResult pivot = nir::PivotTip(tool, poses, args.pivot_options);
    std::cerr << fmt::format("learn: pivot from {} poses of {} frames: tip ({:.3f}, {:.3f}, {:.3f}) mm, pivot RMS "
                             "{:.3f} mm, rotation {:.1f} deg\n",
                             pivot.poses_used, frames, tool->tip->x(), tool->tip->y(), tool->tip->z(), pivot.rms_mm,
                             pivot.orientation_difference_deg);
    (*summary)["pivot"] = {{"tip", {tool->tip->x(), tool->tip->y(), tool->tip->z()}}, {"poses_used", pivot.poses_used},
                           {"frames", frames}, {"rms_mm", pivot.rms_mm}};
    return "";
  } catch (const nir::PivotCalibrationError& e) {
    (*summary)["pivot"] = {{"outcome", nir::ToString(e.outcome())}, {"message", e.what()}, {"frames", frames}};
    return fmt::format("{} ({} poses of the learned tool in {} frames)", e.what(), poses.size(), frames);
  }
}

void CheckArguments(const LearnArguments& args, const std::string& name) {
  if (args.out.empty()) throw std::invalid_argument("--learn needs --out NAME.json");
  if (args.input.empty() && args.cameras.empty() && !args.simulate)
    throw std::invalid_argument("--learn needs a source: --input SEQ, --cameras LEFT_ID,RIGHT_ID or --simulate --scene S");
  const bool tip = args.pivot || !args.pivot_input.empty() || !args.pivot_scene.empty();
  if (!nir::IsValidToolName(name) || name.size() > (tip ? 7u : 11u))
    throw std::invalid_argument(fmt::format("the tool name \"{}\" (from --out, or --name) is not a legal name: letters and "
                                            "digits, starting with a letter, at most 11 characters (7 with a tip, as "
                                            "--pivot adds)",
                                            name));
  if (!args.pivot_input.empty() && !args.pivot_scene.empty())
    throw std::invalid_argument("--pivot-input and --pivot-scene: give one source of pivot frames");
}

}  // namespace

int RunToolLearning(const LearnArguments& args) {
  const std::string name = args.name.empty() ? std::filesystem::path(args.out).stem().string() : args.name;
  CheckArguments(args, name);
  nir::RunSetup run = nir::OpenRun(SourceRequest(args, args.input, args.scene));
  nir::ToolLearningOptions options;
  options.target_uncertainty_mm = args.target_uncertainty_mm;
  options.min_rotation_deg = args.min_rotation_deg;
  nir::ToolLearner learner(options);
  const Collected collected = CollectViews(run, learner, args);
  if (collected.frames % 30 != 0) PrintProgress(learner.Progress(), args.json);  // else printed last
  nir::LearnedTool learned;
  try {
    learned = learner.Finish(name);
  } catch (const nir::ToolLearningError& e) {
    std::cerr << fmt::format("nirtrack tools --learn: refused after {} frames ({}): {}\n", collected.frames,
                             collected.stopped, e.what());
    if (args.json) std::cout << nlohmann::json{{"refused", e.what()}, {"frames", collected.frames}}.dump() << "\n";
    return 1;
  }
  nlohmann::json summary = {{"name", name}, {"out", args.out}, {"dof", learned.tool.dof},
                            {"markers", learned.tool.markers.size()}, {"views", learned.progress.views},
                            {"stopped", collected.stopped}, {"rms_residual_mm", learned.rms_residual_mm},
                            {"marker_uncertainty_mm", learned.marker_uncertainty_mm}};
  std::string pivot_refusal;
  if (args.pivot || !args.pivot_input.empty() || !args.pivot_scene.empty())
    pivot_refusal = PivotForTip(run, args, &learned.tool, &summary);
  nir::WriteLearnedToolFile(learned.tool, args.out);
  double worst = 0.0;
  for (double u : learned.marker_uncertainty_mm) worst = std::max(worst, u);
  std::cerr << fmt::format("learned {} -> {} ({} markers{}{}, at least {} visible{}) from {} views, {}: marker uncertainty "
                           "up to {:.4f} mm, fit residual RMS {:.3f} mm\n",
                           name, args.out, learned.tool.markers.size(), learned.tool.dof == 5 ? " on a line, 5-DOF" : "",
                           learned.tool.facing ? ", facing side" : "", learned.tool.min_visible_markers,
                           learned.tool.tip ? ", tip from the pivot" : "", learned.progress.views, collected.stopped,
                           worst, learned.rms_residual_mm);
  const nir::LearnedToolCheck check = nir::CheckLearnedTool(learned.tool, run.tools, args.tolerance_mm);
  for (const std::string& finding : check.findings) (args.json ? std::cerr : std::cout) << finding << "\n";
  const bool ambiguous = !check.identifiable;
  const std::string verdict = ambiguous ? "the learned tool cannot be told apart" : "the learned tool is identifiable";
  summary["identifiable"] = !ambiguous;
  if (!pivot_refusal.empty())
    std::cerr << "nirtrack tools --learn: written without a tip, the pivot was refused: " << pivot_refusal << "\n";
  if (args.json) std::cout << nlohmann::json{{"learned", summary}}.dump() << "\n";
  else std::cout << verdict << "\n";
  if (!pivot_refusal.empty()) return 4;
  return ambiguous ? 3 : 0;
}

}  // namespace nirtrack
