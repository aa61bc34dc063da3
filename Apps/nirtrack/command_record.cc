// nirtrack record: records a stereo sequence folder from two Aravis cameras (docs/interfaces.md).
// Frames are written one by one as they arrive, so an interruption or a lost camera loses nothing
// already recorded.
#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Sequence/plus_sequence_file.h"
#include "Sequence/sequence_folder.h"
#include "Tracking/frame_processor.h"
#include "capture_flags.h"
#include "command_registry.h"
#ifdef NIR_HAVE_ARAVIS
#include "Capture/aravis_stereo_source.h"
#endif

namespace {

std::atomic<bool> g_interrupted{false};
void OnInterrupt(int) { g_interrupted.store(true); }

struct RecordArguments {
  std::vector<std::string> cameras;
  std::string out;
  std::int64_t frames = 0;  // 0: until interrupted
  double duration_s = 0.0;
  std::string rig;
  std::vector<std::string> tools;  // with --rig: track every frame into <out>/<name>.igs.mha
  nirtrack::CaptureFlags capture;
  double tolerance_ms = 0.0;
  bool json = false;
};

int RunRecord(const RecordArguments& args) {
#ifdef NIR_HAVE_ARAVIS
  // Standard output carries --json; the capture supervisor's log lines go to standard error.
  if (!spdlog::get("record")) spdlog::set_default_logger(spdlog::stderr_color_mt("record"));
  namespace fs = std::filesystem;
  if (args.cameras.size() != 2)
    throw std::runtime_error("--cameras takes two ids, LEFT,RIGHT (got " +
                             std::to_string(args.cameras.size()) + ")");
  for (const char* side : {"left", "right"}) {
    const fs::path dir = fs::path(args.out) / side;
    std::error_code error;
    if (fs::is_directory(dir, error) && !fs::is_empty(dir, error))
      throw std::runtime_error(dir.string() + " already holds images: choose a new --out folder");
  }
  std::optional<nir::StereoRig> rig;
  if (!args.rig.empty()) rig = nir::LoadRig(args.rig);
  std::vector<nir::ToolDefinition> tools;
  if (!args.tools.empty()) {
    if (!rig) throw std::invalid_argument("--tools needs the calibrated rig (--rig F): poses are triangulated with it");
    tools = nir::LoadToolDefinitions(args.tools);
    if (tools.empty()) throw std::invalid_argument("no tool definitions found in --tools");
  }

  nir::AravisStereoOptions options = nir::MakeAravisStereoOptions(nirtrack::ToCaptureOptions(args.capture));
  if (!(options.give_up_after_s > 0.0)) throw std::invalid_argument("--timeout must be > 0 s");
  options.pairing_tolerance_s = args.tolerance_ms * 1e-3;
  nir::AravisStereoSource source(args.cameras[0], args.cameras[1], options);
  for (const auto* camera : {source.left(), source.right()})
    for (const auto& warning : camera->warnings()) std::cerr << "nirtrack record: warning: " << warning << "\n";

  nir::SequenceWriter writer(args.out);
  if (rig) {
    if (!rig->camera_serials.empty() &&
        (rig->camera_serials.size() != 2 || rig->camera_serials[0] != source.left_info().serial ||
         rig->camera_serials[1] != source.right_info().serial))
      std::cerr << "nirtrack record: warning: " << args.rig << " was calibrated for cameras "
                << fmt::format("{}", fmt::join(rig->camera_serials, ",")) << ", recording "
                << source.left_info().serial << "," << source.right_info().serial << "\n";
    writer.WriteRig(*rig);
  }
  // With tools, every frame is also tracked and its poses appended to a PLUS sequence metafile that
  // Slicer opens as transform sequences (complete after every frame, like the images).
  std::unique_ptr<nir::FrameProcessor> processor;
  std::unique_ptr<nir::PlusSequenceWriter> plus;
  if (!tools.empty()) {
    writer.WriteTools(tools);
    processor = std::make_unique<nir::FrameProcessor>(*rig, tools);
    const fs::path folder = fs::path(args.out).lexically_normal();
    const std::string name = folder.has_filename() ? folder.filename().string() : folder.parent_path().filename().string();
    plus = std::make_unique<nir::PlusSequenceWriter>((folder / (name + ".igs.mha")).string(), nir::PlusSequenceTools(tools));
  }
  if (!args.json) std::cerr << "recording " << source.Describe() << " into " << args.out << "\n";
  for (const auto& line : source.settings_report()) std::cerr << "camera settings: " << line << "\n";

  g_interrupted.store(false);
  auto previous_int = std::signal(SIGINT, OnInterrupt);
  auto previous_term = std::signal(SIGTERM, OnInterrupt);
  const auto start = std::chrono::steady_clock::now();
  std::int64_t written = 0;
  std::string stopped = "interrupted";
  std::string failure;
  while (true) {
    if (g_interrupted.load()) break;
    if (args.frames > 0 && written >= args.frames) {
      stopped = "frames";
      break;
    }
    if (args.duration_s > 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >=
            args.duration_s) {
      stopped = "duration";
      break;
    }
    try {
      auto frame = source.Next();
      if (!frame) {
        stopped = "source-ended";
        break;
      }
      writer.Write(*frame);
      if (processor) plus->Append(processor->Process(*frame).tracked);
      ++written;
    } catch (const nir::SourceError& e) {
      stopped = "camera-lost";
      failure = e.what();
      break;
    }
  }
  std::signal(SIGINT, previous_int);
  std::signal(SIGTERM, previous_term);

  const nir::CaptureHealthSnapshot health = source.health()->Snapshot();
  if (args.json) {
    nlohmann::json j{{"out", args.out},
                     {"frames", written},
                     {"stopped", stopped},
                     {"dropped_left", source.pairer().dropped_left()},
                     {"dropped_right", source.pairer().dropped_right()},
                     {"cameras", nir::CaptureHealthToJson(health)},
                     {"error", failure}};
    std::cout << j.dump() << "\n";
  } else {
    std::cerr << fmt::format("recorded {} frames into {} ({}); {}\n", written, args.out, stopped, health.StatusText());
  }
  if (!failure.empty())
    throw std::runtime_error(fmt::format("{} ({} frames kept in {})", failure, written, args.out));
  return 0;
#else
  throw std::runtime_error("this nirtrack was built without Aravis (NIR_WITH_ARAVIS, aravis-0.8)");
#endif
}

}  // namespace

NIR_REGISTER_COMMAND(record, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<RecordArguments>();
  app.description(
      "Record a stereo sequence folder (left/, right/, timestamps.csv) from two Aravis cameras, "
      "until --frames, --duration or Ctrl-C");
  app.add_option("--cameras", args->cameras,
                 "LEFT,RIGHT: Aravis device ids, serial numbers or addresses (see nirtrack cameras)")
      ->required()
      ->delimiter(',');
  app.add_option("--out", args->out, "Sequence folder to create")->required();
  app.add_option("--frames", args->frames, "Stop after this many stereo frames (0: no limit)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--duration", args->duration_s, "Stop after this many seconds (0: no limit)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--rig", args->rig, "Rig file to copy into the sequence as rig.yml");
  app.add_option("--tools", args->tools,
                 "Tool definition files or folders (needs --rig): every frame is also tracked into "
                 "OUT/<name>.igs.mha, a PLUS sequence Slicer opens");
  nirtrack::AddCaptureFlags(app, args->capture, "Free-run frame rate, Hz (default: the camera's)", 2.0,
                            "--rate,--frame-rate", "--timeout,--give-up-after");
  app.add_option("--tolerance-ms", args->tolerance_ms,
                 "Largest left/right timestamp difference of a pair (default: half a frame period)");
  app.add_flag("--json", args->json, "Print one JSON summary object");
  return [args] { return RunRecord(*args); };
});
