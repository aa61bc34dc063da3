// nirtrack track --rig F --tools F_OR_DIR... --input SEQ [--out results.jsonl | run.igs.mha]
// (docs/interfaces.md): tracks a recorded sequence folder frame by frame (detection, recognition, pose:
// Tracking's FrameProcessor) into the tracking JSON Lines, every configured tool on every line, or into a
// PLUS sequence metafile when --out ends in .mha (.igs.mha, .seq.mha), written frame by frame. Without --rig or
// --tools the sequence's own rig.yml and tools/ are used (simulated sequences carry them).
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Sequence/plus_sequence_file.h"
#include "Sequence/sequence_folder.h"
#include "Sequence/tracking_jsonl.h"
#include "Tracking/frame_processor.h"
#include "Session/run_setup.h"
#include "command_registry.h"

namespace {

struct TrackArguments {
  std::string input;
  std::string rig;
  std::vector<std::string> tools;
  std::string out;
  std::string detector = "default";
  std::string recognizer = "default";
  int full_search_every = 20;
  bool whole_image = false;
  std::string pose_method = "rigid";
  double max_tip_error = 0.5;
  double marker_allowance = 0.05;
  std::string reference;
  std::string rig_check = "off";
  bool json = false;
};

// The run's rig health into the summary (`rig_health`, with the frames spent in each state), and its
// part of the summary line.
std::string ReportRigHealth(const nir::RigHealthMonitor& rig_health,
                            const std::map<std::string, std::size_t>& frames_in_state, nlohmann::json& summary) {
  const nir::RigHealthSnapshot health = rig_health.Snapshot();
  nlohmann::json j = nir::RigHealthToJson(health);
  j["frames_in_state"] = frames_in_state;
  summary["rig_health"] = j;
  std::string counts;
  for (const auto& [state, count] : frames_in_state) counts += fmt::format("{}{} {}", counts.empty() ? "" : ", ", state, count);
  return fmt::format("; {} (frames: {})", health.StatusText(), counts);
}

int RunTrack(const TrackArguments& args) {
  const nir::SequenceReader reader(args.input);
  const nir::StereoRig rig = nir::ResolveSequenceRig(args.rig, reader);
  const std::vector<nir::ToolDefinition> tools = nir::ResolveSequenceTools(args.tools, reader);
  nir::FrameProcessorOptions options = nir::MakeProcessorOptions(
      args.detector, args.recognizer, args.pose_method, args.max_tip_error, args.marker_allowance, args.reference);
  options.full_search_every = args.full_search_every;
  options.windowed_detection = !args.whole_image;
  nir::FrameProcessor processor(rig, tools, options);
  std::shared_ptr<nir::RigHealthMonitor> rig_health;
  if (args.rig_check != "off") {
    nir::RigHealthOptions health_options;
    health_options.enforce = args.rig_check == "on";
    health_options.max_position_error_mm = args.max_tip_error;  // the pose gate's bound, and off with it
    rig_health = std::make_shared<nir::RigHealthMonitor>(rig, tools, health_options);
    processor.SetRigHealthMonitor(rig_health);
  }
  std::map<std::string, std::size_t> frames_in_state;
  std::uint64_t rig_generation = 0;

  const bool plus = !args.out.empty() && nir::IsPlusSequencePath(args.out);
  std::unique_ptr<nir::PlusSequenceWriter> plus_writer;
  if (plus) plus_writer = std::make_unique<nir::PlusSequenceWriter>(args.out, nir::PlusSequenceTools(tools),
                                                                    args.reference.empty() ? "Tracker" : args.reference);
  std::ofstream file;
  if (!args.out.empty() && !plus) {
    file.open(args.out);
    if (!file) throw std::runtime_error(fmt::format("cannot write {}", args.out));
  }
  std::ostream& lines = args.out.empty() ? std::cout : file;
  std::vector<std::size_t> visible(tools.size(), 0);
  double detect_ms = 0.0, recognize_ms = 0.0, pose_ms = 0.0, total_ms = 0.0;
  // A frame whose images cannot be read (missing, truncated, unreadable) is reported and left out;
  // the others are still tracked and written, and the run ends with an error naming the count.
  std::size_t unreadable = 0, frames_written = 0;
  std::uintmax_t written = 0;
  std::string first_unreadable;
  for (std::size_t i = 0; i < reader.size(); ++i) {
    nir::StereoFrame frame;
    try {
      frame = reader.Read(i);
    } catch (const nir::SequenceError& e) {
      spdlog::error("{} (frame left out)", e.what());
      if (unreadable++ == 0) first_unreadable = e.what();
      continue;
    }
    nir::ProcessedFrame processed;
    try {
      processed = processor.Process(frame);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("frame {}: {}", frame.name, e.what()));
    }
    for (std::size_t t = 0; t < tools.size(); ++t) visible[t] += processed.tracked.tools[t].visible;
    if (rig_health) {
      const nir::RigHealthSnapshot health = rig_health->Snapshot();
      ++frames_in_state[nir::ToString(health.state)];
      if (health.generation != rig_generation) {
        rig_generation = health.generation;
        spdlog::info("frame {}: {}", frame.name, health.StatusText());
      }
    }
    detect_ms += processed.timings.detect_left_ms + processed.timings.detect_right_ms;
    recognize_ms += processed.timings.recognize_ms;
    pose_ms += processed.timings.pose_ms;
    total_ms += processed.timings.total_ms;
    if (plus_writer) {
      plus_writer->Append(processed.tracked);
      continue;
    }
    const std::string line = nir::TrackedFrameToJsonLine(processed.tracked) + "\n";
    lines << line;
    if (file.is_open()) {
      // Every line is flushed: a full disk loses no complete line, and the partial one is cut off so
      // that the file stays valid JSON Lines.
      lines.flush();
      if (!lines) {
        file.close();
        std::error_code ignored;
        std::filesystem::resize_file(args.out, written, ignored);
        throw std::runtime_error(fmt::format("error writing {} at frame {} (disk full?); the {} frames before it are kept",
                                             args.out, frame.name, frames_written));
      }
      written += line.size();
      ++frames_written;
    }
  }
  if (plus_writer) plus_writer->Close();
  lines.flush();
  if (!lines) throw std::runtime_error(fmt::format("error writing {}", args.out.empty() ? "standard output" : args.out));
  if (unreadable > 0)
    throw std::runtime_error(fmt::format("{} of {} frames could not be read and are not in the output (first: {})",
                                         unreadable, reader.size(), first_unreadable));

  const double n = reader.size() ? static_cast<double>(reader.size()) : 1.0;
  nlohmann::json summary = {{"frames", reader.size()},
                            {"detector", args.detector},
                            {"recognizer", args.recognizer},
                            {"pose_method", args.pose_method},
                            {"mean_ms", {{"detect_both_views", detect_ms / n},
                                         {"recognize", recognize_ms / n},
                                         {"pose", pose_ms / n},
                                         {"stereo_frame", total_ms / n}}}};
  if (!args.out.empty()) summary["out"] = args.out;
  for (std::size_t t = 0; t < tools.size(); ++t) summary["visible_frames"][tools[t].name] = visible[t];
  const std::string rig_line = rig_health ? ReportRigHealth(*rig_health, frames_in_state, summary) : "";
  // The JSON Lines own standard output when there is no --out: the summary then goes to stderr.
  std::ostream& report = args.out.empty() ? std::cerr : std::cout;
  if (args.json) {
    report << summary.dump() << "\n";
  } else if (!args.out.empty()) {
    std::string per_tool;
    for (std::size_t t = 0; t < tools.size(); ++t)
      per_tool += fmt::format("{}{} {}/{}", t ? ", " : "", tools[t].name, visible[t], reader.size());
    report << fmt::format("{} frames tracked ({} detector, {} recognizer, {:.2f} ms per stereo frame); visible: {} -> {}{}\n",
                          reader.size(), args.detector, args.recognizer, total_ms / n, per_tool, args.out, rig_line);
  }
  return 0;
}

}  // namespace

NIR_REGISTER_COMMAND(track, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<TrackArguments>();
  app.description("Track a recorded sequence folder into tracking JSON Lines (every tool on every line)");
  app.add_option("--input", args->input, "Sequence folder (left/, right/)")->required();
  app.add_option("--rig", args->rig, "Stereo rig file (default: SEQ/rig.yml)");
  app.add_option("--tools", args->tools, "Tool definition files or folders of *.json (default: SEQ/tools/)");
  app.add_option("--out", args->out,
                 "Write the JSON Lines here (default: standard output); a name ending in .mha (run.igs.mha, "
                 "run.seq.mha) writes a PLUS sequence metafile instead");
  app.add_option("--detector", args->detector, "Marker detector: default or paper")
      ->check(CLI::IsMember({"default", "paper"}));
  app.add_option("--recognizer", args->recognizer, "Recognizer: default or paper")
      ->check(CLI::IsMember({"default", "paper"}));
  app.add_option("--full-search-every", args->full_search_every,
                 "Tracking mode (default recognizer): a full search at least every N frames (1: every frame)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_flag("--whole-image", args->whole_image,
               "Tracking mode: detect the whole image every frame, not only around the tracked tools");
  app.add_option("--pose-method", args->pose_method,
                 "rigid (least-squares fit of all markers) or paper (eq. 18-21)")
      ->check(CLI::IsMember({"rigid", "paper"}));
  app.add_option("--max-tip-error", args->max_tip_error,
                 "Not visible when the tip's predicted RMS error exceeds this, mm (0: no gate)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--marker-allowance", args->marker_allowance,
                 "Per-marker error the outlier test allows beyond the measured uncertainty (tool manufacture, "
                 "calibration), mm")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e3));
  app.add_option("--reference", args->reference, "Report poses relative to this configured tool");
  app.add_option("--rig-check", args->rig_check,
                 "on: check the rig against the tracked tools every frame (no tool valid until checked, none "
                 "while BUMPED; docs/calibration.md); report: check and report it, tools as tracked; off: trust "
                 "the rig file")
      ->capture_default_str()
      ->check(CLI::IsMember({"on", "report", "off"}));
  app.add_flag("--json", args->json, "Print the summary as one JSON object (stderr without --out)");
  return [args] { return RunTrack(*args); };
});
