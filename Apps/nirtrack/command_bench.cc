// nirtrack bench: the pipeline stages timed side by side on the same rendered frames, in one run
// (docs/interfaces.md). Medians over frames; ratios between columns are what to compare, since absolute
// times on a shared machine are noisy. Each step below is one function; RunBench runs them in order and
// prints the figures as text, JSON or the Markdown table that docs/results/bench.md holds.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <tuple>
#include <nlohmann/json.hpp>

#include "Testing/detection_timing.h"
#include "Detection/marker_detector.h"
#include "Testing/recognition_timing.h"
#include "Recognition/recognizer.h"
#include "Simulation/scene.h"
#include "Simulation/stereo_simulator.h"
#include "Testing/latency_measurement.h"
#include "Tracking/frame_processor.h"
#include "Tracking/pipeline.h"
#include "Testing/recognition_protocol.h"
#include "command_registry.h"

namespace {

struct BenchArguments {
  std::string scene = NIR_RESOURCES_DIR "/Scenes/bench.json";
  int frames = 20;
  int repeats = 3;
  double latency_seconds = 3.0;
  double rate_hz = 210.0;
  int clients = 10;
  int timing_frames = 40;
  int protocol_frames = 1000;
  bool skip_latency = false;
  bool json = false;
  bool markdown = false;
};

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

double ElapsedMs(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

constexpr int kToolCounts[] = {1, 2, 3, 10, 25};

// Rendered once; every stage below sees the same frames.
struct RenderedFrames {
  std::vector<nir::StereoFrame> frames;
  std::vector<double> render_ms;
};

RenderedFrames RenderFrames(const nir::Scene& scene, int count) {
  nir::StereoSimulator simulator(scene);
  RenderedFrames rendered;
  for (int i = 0; i < count; ++i) {
    const auto start = std::chrono::steady_clock::now();
    rendered.frames.push_back(simulator.Render(i).frame);
    rendered.render_ms.push_back(ElapsedMs(start));
  }
  return rendered;
}

// Detection, per view: both detectors, OpenCV's SimpleBlobDetector and a bare pixel pass. Also returns
// the default detector's centres of each frame, for recognition.
struct DetectionTimes {
  std::vector<double> detect_default, detect_paper, simple_blob, pixel_pass;
  std::vector<std::pair<nir::ViewDetections, nir::ViewDetections>> detections;
};

DetectionTimes TimeDetection(const std::vector<nir::StereoFrame>& frames, const nir::StereoRig& rig, int repeats) {
  const auto default_detector = nir::MakeMarkerDetector("default");
  const auto paper_detector = nir::MakeMarkerDetector("paper");
  DetectionTimes t;
  for (const auto& frame : frames) {
    for (int view = 0; view < 2; ++view) {
      const cv::Mat& image = view == 0 ? frame.left : frame.right;
      const nir::CameraModel& camera = view == 0 ? rig.left : rig.right;
      t.detect_default.push_back(nir::TimeDetectorMs(*default_detector, image, camera, repeats));
      t.detect_paper.push_back(nir::TimeDetectorMs(*paper_detector, image, camera, repeats));
      t.simple_blob.push_back(nir::TimeSimpleBlobDetectorMs(image, repeats));
      t.pixel_pass.push_back(nir::TimePixelPassMs(image, repeats));
    }
    t.detections.emplace_back(default_detector->Detect(frame.left, rig.left),
                              default_detector->Detect(frame.right, rig.right));
  }
  return t;
}

// Recognition on the default detector's centres of the same frames: median ms and tools found per frame.
std::pair<double, double> TimeRecognition(
    const std::string& name, const nir::StereoRig& rig, const std::vector<nir::ToolDefinition>& tools,
    const std::vector<std::pair<nir::ViewDetections, nir::ViewDetections>>& detections, int repeats) {
  auto recognizer = nir::MakeRecognizer(name, rig, tools);
  std::vector<double> samples;
  std::size_t found = 0;
  for (int r = 0; r < repeats; ++r) {
    for (const auto& [left, right] : detections) {
      const auto start = std::chrono::steady_clock::now();
      found += recognizer->Recognize(left, right).tools.size();
      samples.push_back(ElapsedMs(start));
    }
  }
  return std::make_pair(Median(samples), static_cast<double>(found) / samples.size());
}

// The whole stereo frame: both detections, recognition, pose. Median ms, tools visible per frame, and
// the median of each stage.
std::tuple<double, double, nlohmann::json> TimeStereoFrame(const std::string& detector, const std::string& recognizer,
                                                           const nir::StereoRig& rig,
                                                           const std::vector<nir::ToolDefinition>& tools,
                                                           const std::vector<nir::StereoFrame>& frames, int repeats) {
  nir::FrameProcessorOptions options;
  options.detector = detector;
  options.recognizer = recognizer;
  nir::FrameProcessor processor(rig, tools, options);
  std::vector<double> total, detect, recognize, pose;
  int visible = 0;
  for (int r = 0; r < repeats; ++r) {
    for (const auto& frame : frames) {
      const nir::ProcessedFrame processed = processor.Process(frame);
      total.push_back(processed.timings.total_ms);
      detect.push_back(processed.timings.detect_left_ms + processed.timings.detect_right_ms);
      recognize.push_back(processed.timings.recognize_ms);
      pose.push_back(processed.timings.pose_ms);
      for (const auto& t : processed.tracked.tools) visible += t.visible;
    }
  }
  nlohmann::json breakdown = {{"detect_both_views", Median(detect)}, {"recognize", Median(recognize)},
                              {"pose", Median(pose)}};
  return std::make_tuple(Median(total), static_cast<double>(visible) / total.size(), breakdown);
}

// Recognition against the number of tools (synthetic centres, the paper's Table 4 protocol: 4 loose
// spheres), both recognizers where the paper's applies (its three tool types).
nlohmann::json TimeRecognitionByToolCount(const nir::StereoRig& rig, int timing_frames, int repeats) {
  nlohmann::json by_tools = nlohmann::json::object();
  for (int count : kToolCounts) {
    const auto timing_tools = nir::TimingTools(count);
    nir::TimingFrameOptions frame_options;
    frame_options.frames = timing_frames;
    const auto frames = nir::MakeTimingFrames(rig, timing_tools, frame_options);
    nlohmann::json entry;
    auto recognizer = nir::MakeRecognizer("default", rig, timing_tools);
    const nir::TimingSummary summary = nir::TimeRecognizer(*recognizer, frames, repeats);
    entry["default"] = summary.median_ms;
    entry["default_tools_found_per_frame"] = summary.tools_found_per_frame;
    if (count <= 3) {
      auto paper = nir::MakeRecognizer("paper", rig, timing_tools);
      const nir::TimingSummary paper_summary = nir::TimeRecognizer(*paper, frames, repeats);
      entry["paper"] = paper_summary.median_ms;
      entry["paper_tools_found_per_frame"] = paper_summary.tools_found_per_frame;
    }
    by_tools[std::to_string(count)] = entry;
  }
  return by_tools;
}

// The paper's recognition protocol (sec. 3.2) on synthetic centres (0.02 px noise): two of A, B, C
// at random facing the rig, 1.2-1.8 m, clean and with 4 loose spheres and 3 glints per view; found
// rate, wrong poses (wrong tool or tip > 2 mm off), marker and tip errors. The rendered version is
// `nirtrack eval --experiment recognition`.
nlohmann::json RunProtocol(int protocol_frames) {
  nlohmann::json protocol = nlohmann::json::object();
  const std::vector<nir::ToolDefinition> paper_tools = {nir::PaperTool('A'), nir::PaperTool('B'), nir::PaperTool('C')};
  for (const std::string recognizer : {"default", "paper"})
    for (const bool interference : {false, true}) {
      nir::RecognitionProtocolOptions options;
      options.frames = protocol_frames;
      options.recognizer = recognizer;
      if (recognizer == "paper") options.pose.method = nir::PoseMethod::kPaperFrame;
      if (interference) {
        options.loose_spheres = 4;
        options.glints_per_view = 3;
      }
      const nir::RecognitionProtocolResult r = nir::RunRecognitionProtocol(nir::PaperRig(), paper_tools, options);
      protocol[recognizer][interference ? "interference" : "clean"] = {
          {"tool_frames_visible", r.tool_frames_visible}, {"found", r.found}, {"rate_pct", 100.0 * r.rate()},
          {"wrong_identity", r.wrong_identity},          {"wrong_tip", r.wrong_tip},
          {"marker_rms_mm", r.marker_rms_mm},            {"tip_rms_mm", r.tip_rms_mm},
          {"tip_max_mm", r.tip_max_mm}};
    }
  return protocol;
}

// End-to-end latency: the frames offered at a fixed rate through the pipeline and server to TCP clients.
nlohmann::json MeasureLatency(const BenchArguments& args, const nir::StereoRig& rig,
                              const std::vector<nir::ToolDefinition>& tools,
                              const std::vector<nir::StereoFrame>& frames) {
  nir::StreamingLatencyOptions latency_options;
  latency_options.rate_hz = args.rate_hz;
  latency_options.clients = args.clients;
  latency_options.duration_s = args.latency_seconds;
  auto processor = std::make_shared<nir::FrameProcessor>(rig, tools);
  const nir::StreamingLatencyResult latency =
      nir::MeasureStreamingLatency(frames, nir::MakeFrameFunction(processor), tools, latency_options);
  nlohmann::json out = nir::StreamingLatencyToJson(latency);
  out["p50_ms"] = latency.end_to_end.p50_ms;
  out["p99_ms"] = latency.end_to_end.p99_ms;
  return out;
}

void PrintText(const nlohmann::json& out, const BenchArguments& args, const std::string& scene_source) {
  const auto& s = out["stages"];
  const auto& breakdown_default = out["stereo_frame_breakdown"]["default"];
  const auto& by_tools = out["recognize_by_tool_count"];
  std::cout << fmt::format("nirtrack bench: {} frames of {} ({}), medians in ms\n", args.frames,
                           out["image"].get<std::string>(), scene_source);
  std::cout << fmt::format("render stereo frame     {:8.3f}\n", s["render_stereo"]["default"].get<double>());
  std::cout << fmt::format("detect one view         default {:8.3f}  paper {:8.3f}  simple_blob {:8.3f}  pixel_pass {:8.3f}\n",
                           s["detect_view"]["default"].get<double>(), s["detect_view"]["paper"].get<double>(),
                           s["detect_view"]["simple_blob"].get<double>(), s["detect_view"]["pixel_pass"].get<double>());
  std::cout << fmt::format("  paper / default {:.1f}x; default / pixel pass {:.1f}x\n",
                           out["ratios"]["paper_over_default_detect"].get<double>(),
                           out["ratios"]["default_detect_over_pixel_pass"].get<double>());
  std::cout << fmt::format("recognize               default {:8.3f}  paper {:8.3f}\n",
                           s["recognize"]["default"].get<double>(), s["recognize"]["paper"].get<double>());
  std::cout << fmt::format("whole stereo frame      default {:8.3f}  paper {:8.3f}  (tools visible per frame {:.2f} / {:.2f})\n",
                           s["stereo_frame"]["default"].get<double>(), s["stereo_frame"]["paper"].get<double>(),
                           out["tools_visible_per_frame"]["default"].get<double>(),
                           out["tools_visible_per_frame"]["paper"].get<double>());
  std::cout << fmt::format("  default: detect both views {:.3f}, recognize {:.3f}, pose {:.3f}\n",
                           breakdown_default["detect_both_views"].get<double>(),
                           breakdown_default["recognize"].get<double>(), breakdown_default["pose"].get<double>());
  std::cout << "recognize by tool count (synthetic centres, 4 loose spheres):\n";
  for (int count : kToolCounts) {
    const auto& entry = by_tools[std::to_string(count)];
    std::cout << fmt::format("  {:>2} tools             default {:8.3f}", count, entry["default"].get<double>());
    if (entry.contains("paper")) std::cout << fmt::format("  paper {:8.3f}", entry["paper"].get<double>());
    std::cout << "\n";
  }
  if (out.contains("recognition_protocol")) {
    const auto& protocol = out["recognition_protocol"];
    std::cout << fmt::format("recognition protocol ({} frames, 2 tools at random, synthetic centres 0.02 px):\n",
                             args.protocol_frames);
    for (const std::string recognizer : {"default", "paper"})
      for (const char* condition : {"clean", "interference"}) {
        const auto& r = protocol[recognizer][condition];
        std::cout << fmt::format("  {:<8} {:<22} found {:6.2f} %  wrong {} / {}  marker RMS {:.3f} mm  tip RMS {:.3f} mm\n",
                                 recognizer, std::string(condition) == "clean" ? "clean" : "+4 spheres +glints",
                                 r["rate_pct"].get<double>(), r["wrong_identity"].get<int>(), r["wrong_tip"].get<int>(),
                                 r["marker_rms_mm"].get<double>(), r["tip_rms_mm"].get<double>());
      }
  }
  if (out.contains("latency")) {
    std::cout << fmt::format("end-to-end latency at {:.0f} Hz, {} clients: p50 {:.3f} ms, p99 {:.3f} ms\n", args.rate_hz,
                             args.clients, out["latency"]["p50_ms"].get<double>(), out["latency"]["p99_ms"].get<double>());
  }
}

// The same figures as Markdown tables, for docs/results/bench.md (generated, not edited by hand).
void PrintMarkdown(const nlohmann::json& out, const BenchArguments& args, const std::string& scene_source) {
  const auto& s = out["stages"];
  const auto& b = out["stereo_frame_breakdown"];
  std::cout << fmt::format("Generated by `nirtrack bench --markdown --frames {} --repeats {} --protocol-frames {}{}`: {} "
                           "frames of {} ({}), medians in ms on one core.\n\n",
                           args.frames, args.repeats, args.protocol_frames,
                           args.skip_latency ? " --no-latency" : fmt::format(" --latency-seconds {:g}", args.latency_seconds),
                           args.frames, out["image"].get<std::string>(), scene_source);
  std::cout << "| stage | default | paper | simple_blob | pixel_pass |\n|---|---|---|---|---|\n";
  std::cout << fmt::format("| render stereo frame | {:.3f} | - | - | - |\n", s["render_stereo"]["default"].get<double>());
  std::cout << fmt::format("| detect one view | {:.3f} | {:.3f} | {:.3f} | {:.3f} |\n",
                           s["detect_view"]["default"].get<double>(), s["detect_view"]["paper"].get<double>(),
                           s["detect_view"]["simple_blob"].get<double>(), s["detect_view"]["pixel_pass"].get<double>());
  std::cout << fmt::format("| recognize | {:.3f} | {:.3f} | - | - |\n", s["recognize"]["default"].get<double>(),
                           s["recognize"]["paper"].get<double>());
  std::cout << fmt::format("| whole stereo frame | {:.3f} | {:.3f} | - | - |\n", s["stereo_frame"]["default"].get<double>(),
                           s["stereo_frame"]["paper"].get<double>());
  for (const char* stage : {"detect_both_views", "recognize", "pose"})
    std::cout << fmt::format("| &nbsp; of which {} | {:.3f} | {:.3f} | - | - |\n", stage,
                             b["default"][stage].get<double>(), b["paper"][stage].get<double>());
  std::cout << fmt::format("| tools visible per frame | {:.2f} | {:.2f} | - | - |\n",
                           out["tools_visible_per_frame"]["default"].get<double>(),
                           out["tools_visible_per_frame"]["paper"].get<double>());
  std::cout << "\nRecognition against the number of tools (synthetic centres, 4 loose spheres), ms:\n\n"
               "| tools | default | paper |\n|---|---|---|\n";
  for (int count : kToolCounts) {
    const auto& entry = out["recognize_by_tool_count"][std::to_string(count)];
    std::cout << fmt::format("| {} | {:.3f} | {} |\n", count, entry["default"].get<double>(),
                             entry.contains("paper") ? fmt::format("{:.3f}", entry["paper"].get<double>()) : "-");
  }
  if (out.contains("recognition_protocol")) {
    std::cout << fmt::format("\nRecognition protocol ({} frames, 2 tools at random, synthetic centres 0.02 px):\n\n"
                             "| recognizer | condition | found % | wrong tool / wrong tip | marker RMS mm | tip RMS mm |\n"
                             "|---|---|---|---|---|---|\n",
                             args.protocol_frames);
    for (const std::string recognizer : {"default", "paper"})
      for (const char* condition : {"clean", "interference"}) {
        const auto& r = out["recognition_protocol"][recognizer][condition];
        std::cout << fmt::format("| {} | {} | {:.2f} | {} / {} | {:.3f} | {:.3f} |\n", recognizer,
                                 std::string(condition) == "clean" ? "clean" : "+4 spheres +glints",
                                 r["rate_pct"].get<double>(), r["wrong_identity"].get<int>(), r["wrong_tip"].get<int>(),
                                 r["marker_rms_mm"].get<double>(), r["tip_rms_mm"].get<double>());
      }
  }
  if (out.contains("latency")) {
    std::cout << fmt::format("\nEnd-to-end latency (frame available -> TRANSFORM written) at {:.0f} Hz, {} clients: "
                             "p50 {:.3f} ms, p99 {:.3f} ms.\n",
                             args.rate_hz, args.clients, out["latency"]["p50_ms"].get<double>(),
                             out["latency"]["p99_ms"].get<double>());
  }
}

int RunBench(const BenchArguments& args) {
  // Per-client connect/disconnect lines of the latency run would bury the figures.
  spdlog::set_level(spdlog::level::warn);
  if (args.frames < 1) throw std::invalid_argument("--frames must be at least 1");
  nir::Scene scene = nir::LoadScene(args.scene);
  const nir::StereoRig rig = scene.rig;
  std::vector<nir::ToolDefinition> tools;
  for (const auto& t : scene.tools) tools.push_back(t.definition);

  const RenderedFrames rendered = RenderFrames(scene, args.frames);
  const std::vector<nir::StereoFrame>& frames = rendered.frames;
  const DetectionTimes detection = TimeDetection(frames, rig, args.repeats);
  const auto [recognize_default, found_default] = TimeRecognition("default", rig, tools, detection.detections, args.repeats);
  const auto [recognize_paper, found_paper] = TimeRecognition("paper", rig, tools, detection.detections, args.repeats);
  const auto [frame_default, visible_default, breakdown_default] =
      TimeStereoFrame("default", "default", rig, tools, frames, args.repeats);
  const auto [frame_paper, visible_paper, breakdown_paper] = TimeStereoFrame("paper", "paper", rig, tools, frames, args.repeats);
  const nlohmann::json by_tools = TimeRecognitionByToolCount(rig, args.timing_frames, args.repeats);
  const nlohmann::json protocol = args.protocol_frames > 0 ? RunProtocol(args.protocol_frames) : nlohmann::json::object();

  nlohmann::json out;
  out["scene"] = scene.source;
  out["frames"] = args.frames;
  out["image"] = fmt::format("{}x{}", rig.left.width(), rig.left.height());
  out["stages"]["render_stereo"] = {{"default", Median(rendered.render_ms)}};
  out["stages"]["detect_view"] = {{"default", Median(detection.detect_default)},
                                  {"paper", Median(detection.detect_paper)},
                                  {"simple_blob", Median(detection.simple_blob)},
                                  {"pixel_pass", Median(detection.pixel_pass)}};
  out["stages"]["recognize"] = {{"default", recognize_default}, {"paper", recognize_paper}};
  out["stages"]["stereo_frame"] = {{"default", frame_default}, {"paper", frame_paper}};
  out["stereo_frame_breakdown"] = {{"default", breakdown_default}, {"paper", breakdown_paper}};
  out["tools_visible_per_frame"] = {{"default", visible_default}, {"paper", visible_paper}};
  out["tools_recognized_per_frame"] = {{"default", found_default}, {"paper", found_paper}};
  out["recognize_by_tool_count"] = by_tools;
  if (!protocol.empty()) out["recognition_protocol"] = protocol;
  out["ratios"] = {{"paper_over_default_detect", Median(detection.detect_paper) / Median(detection.detect_default)},
                   {"default_detect_over_pixel_pass", Median(detection.detect_default) / Median(detection.pixel_pass)}};
  if (!args.skip_latency) out["latency"] = MeasureLatency(args, rig, tools, frames);

  if (args.json) {
    std::cout << out.dump(2) << "\n";
  } else if (args.markdown) {
    PrintMarkdown(out, args, scene.source);
  } else {
    PrintText(out, args, scene.source);
  }
  return 0;
}

}  // namespace

NIR_REGISTER_COMMAND(bench, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<BenchArguments>();
  app.description("Time the pipeline stages side by side on the same rendered frames");
  app.add_option("--scene", args->scene, "Scene to render (default Resources/Scenes/bench.json)");
  app.add_option("--frames", args->frames, "Rendered stereo frames to time on")->check(CLI::PositiveNumber);
  app.add_option("--repeats", args->repeats, "Timed runs per frame and stage")->check(CLI::PositiveNumber);
  app.add_option("--timing-frames", args->timing_frames, "Synthetic frames per tool count")->check(CLI::PositiveNumber);
  app.add_option("--latency-seconds", args->latency_seconds, "Length of the end-to-end latency run")
      ->check(CLI::PositiveNumber);
  app.add_option("--rate", args->rate_hz, "Frame rate of the latency run (Hz)")->check(CLI::Range(1.0, 1000.0));
  app.add_option("--clients", args->clients, "OpenIGTLink clients in the latency run")->check(CLI::Range(1, 100));
  app.add_option("--protocol-frames", args->protocol_frames,
                 "Frames of the recognition protocol on synthetic centres (0: skip)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--no-latency", args->skip_latency, "Skip the end-to-end latency run");
  auto* json = app.add_flag("--json", args->json, "Print one JSON object");
  app.add_flag("--markdown", args->markdown, "Print the figures as Markdown tables (docs/results/bench.md)")
      ->excludes(json);
  return [args] { return RunBench(*args); };
});
