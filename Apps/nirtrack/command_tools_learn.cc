// nirtrack tools --learn (tools_learn.h): frames from the source flags (OpenRun, as serve), the
// markers no known tool explains (the tracker's stray markers) offered to the learner with progress
// lines on stderr, until the target uncertainty, the time limit, the frame limit or the source's end;
// then the tool file, and the ambiguity check against the known tools (tool_symmetry.h).
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "Calibration/tool_learning.h"
#include "Geometry/tool_symmetry.h"
#include "Session/run_setup.h"
#include "tools_learn.h"

namespace nirtrack {
namespace {

void PrintProgress(const nir::ToolLearningProgress& p) {
  std::cerr << fmt::format("learn: frame {}, {} markers seen, {} views of {} markers{}, rotation {:.1f} deg, "
                           "uncertainty {:.4f} mm\n",
                           p.frames, p.markers_seen, p.views, p.marker_count,
                           p.non_rigid ? fmt::format(" ({} not rigid)", p.non_rigid) : "", p.rotation_spread_deg,
                           p.uncertainty_mm);
}

}  // namespace

int RunToolLearning(const LearnArguments& args) {
  if (args.out.empty()) throw std::invalid_argument("--learn needs --out NAME.json");
  if (args.input.empty() && args.cameras.empty() && !args.simulate)
    throw std::invalid_argument("--learn needs a source: --input SEQ, --cameras LEFT_ID,RIGHT_ID or --simulate --scene S");
  const std::string name = args.name.empty() ? std::filesystem::path(args.out).stem().string() : args.name;
  if (!nir::IsValidToolName(name) || name.size() > 11)
    throw std::invalid_argument(fmt::format("the tool name \"{}\" (from --out, or --name) is not a legal name: letters and "
                                            "digits, starting with a letter, at most 11 characters (7 if a tip is added)",
                                            name));
  nir::RunRequest request;
  request.input = args.input;
  request.cameras = nir::ParseCameraPair(args.cameras);
  request.scene = args.scene;
  request.rig = args.rig;
  request.rate_hz = args.cameras.empty() ? 0.0 : 60.0;
  // Known tools: those given, else the tracker's standard set (never a sequence's or scene's own,
  // which would hold the tool being learned).
  request.tools = args.known.empty() ? std::vector<std::string>{std::string(NIR_RESOURCES_DIR) + "/Tools"} : args.known;
  nir::RunSetup run = nir::OpenRun(request);
  nir::FrameProcessor processor(run.rig, run.tools, run.processor);
  nir::ToolLearningOptions options;
  options.target_uncertainty_mm = args.target_uncertainty_mm;
  options.min_rotation_deg = args.min_rotation_deg;
  nir::ToolLearner learner(options);
  const std::vector<Eigen::Vector3d> cameras = {Eigen::Vector3d::Zero(), run.rig.left_from_right().translation()};
  std::optional<double> first_time;
  int frames = 0;
  std::string stopped = "the source ended";
  while (auto frame = run.source->Next()) {
    if (!first_time) first_time = frame->timestamp();
    learner.Add(processor.Process(*frame).tracked.stray_markers, cameras);
    ++frames;
    if (frames % 30 == 0) {
      PrintProgress(learner.Progress());
      if (learner.Done()) {
        stopped = fmt::format("the target uncertainty {:.4f} mm was reached", args.target_uncertainty_mm);
        break;
      }
    }
    if (args.max_frames > 0 && frames >= args.max_frames) {
      stopped = fmt::format("the frame limit {} was reached", args.max_frames);
      break;
    }
    if (args.time_limit_s > 0.0 && frame->timestamp() - *first_time >= args.time_limit_s) {
      stopped = fmt::format("the time limit {:.0f} s was reached", args.time_limit_s);
      break;
    }
  }
  PrintProgress(learner.Progress());
  nir::LearnedTool learned;
  try {
    learned = learner.Finish(name);
  } catch (const nir::ToolLearningError& e) {
    std::cerr << fmt::format("nirtrack tools --learn: refused after {} frames ({}): {}\n", frames, stopped, e.what());
    return 1;
  }
  {
    // min_visible_markers written even at its default, so the file says what it was learned with.
    nlohmann::json written = nir::ToolDefinitionToJson(learned.tool);
    written["min_visible_markers"] = learned.tool.min_visible_markers;
    std::ofstream file(args.out);
    file << written.dump(2) << "\n";
    if (!file) throw nir::ToolFileError(args.out, "cannot write tool file");
  }
  double worst = 0.0;
  for (double u : learned.marker_uncertainty_mm) worst = std::max(worst, u);
  std::cerr << fmt::format("learned {} -> {} ({} markers{}, at least {} visible) from {} views, {}: marker uncertainty "
                           "up to {:.4f} mm, fit residual RMS {:.3f} mm\n",
                           name, args.out, learned.tool.markers.size(), learned.tool.facing ? ", facing side" : "",
                           learned.tool.min_visible_markers, learned.progress.views, stopped, worst,
                           learned.rms_residual_mm);
  std::vector<nir::ToolDefinition> tools = run.tools;
  tools.push_back(learned.tool);
  const nir::ToolSetReport report = nir::CheckToolSet(tools, args.tolerance_mm);
  bool ambiguous = false;
  for (const auto& c : report.coincidences) {
    if (c.first != name && c.second != name) continue;
    ambiguous = ambiguous || !c.facing_distinguishes;
    std::cout << fmt::format("same rigid body: {} and {} (rms {:.3f} mm){}\n", c.first, c.second, c.rms_mm,
                             c.facing_distinguishes ? ", told apart by the side seen" : ", NOT told apart");
  }
  for (const auto& c : report.self_symmetries) {
    if (c.first != name) continue;
    ambiguous = ambiguous || !c.facing_distinguishes;
    std::cout << fmt::format("self-symmetric: {} (rms {:.3f} mm){}\n", c.first, c.rms_mm,
                             c.facing_distinguishes ? ", told apart by the side seen" : ", its pose is ambiguous");
  }
  std::cout << (ambiguous ? "the learned tool cannot be told apart\n" : "the learned tool is identifiable\n");
  return ambiguous ? 3 : 0;
}

}  // namespace nirtrack
