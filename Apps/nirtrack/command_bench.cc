// nirtrack bench: the pipeline stages timed side by side on the same rendered frames, in one run
// (docs/interfaces.md). Medians over frames; ratios between columns are what to compare, since absolute
// times on a shared machine are noisy.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <tuple>
#include <nlohmann/json.hpp>

#include "Detection/detection_timing.h"
#include "Detection/marker_detector.h"
#include "Recognition/recognition_timing.h"
#include "Recognition/recognizer.h"
#include "Simulation/scene.h"
#include "Simulation/stereo_simulator.h"
#include "Streaming/latency_measurement.h"
#include "Tracking/frame_processor.h"
#include "Tracking/pipeline.h"
#include "Tracking/recognition_protocol.h"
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

int RunBench(const BenchArguments& args) {
  // Per-client connect/disconnect lines of the latency run would bury the figures.
  spdlog::set_level(spdlog::level::warn);
  if (args.frames < 1) throw std::invalid_argument("--frames must be at least 1");
  nir::Scene scene = nir::LoadScene(args.scene);
  const nir::StereoRig rig = scene.rig;
  std::vector<nir::ToolDefinition> tools;
  for (const auto& t : scene.tools) tools.push_back(t.definition);

  // Render once; every stage below sees the same frames.
  nir::StereoSimulator simulator(scene);
  std::vector<nir::StereoFrame> frames;
  std::vector<double> render_ms;
  for (int i = 0; i < args.frames; ++i) {
    const auto start = std::chrono::steady_clock::now();
    frames.push_back(simulator.Render(i).frame);
    render_ms.push_back(ElapsedMs(start));
  }

  // Detection, per view.
  const auto default_detector = nir::MakeMarkerDetector("default");
  const auto paper_detector = nir::MakeMarkerDetector("paper");
  std::vector<double> detect_default, detect_paper, simple_blob, pixel_pass;
  std::vector<std::pair<nir::ViewDetections, nir::ViewDetections>> detections;
  for (const auto& frame : frames) {
    for (int view = 0; view < 2; ++view) {
      const cv::Mat& image = view == 0 ? frame.left : frame.right;
      const nir::CameraModel& camera = view == 0 ? rig.left : rig.right;
      detect_default.push_back(nir::TimeDetectorMs(*default_detector, image, camera, args.repeats));
      detect_paper.push_back(nir::TimeDetectorMs(*paper_detector, image, camera, args.repeats));
      simple_blob.push_back(nir::TimeSimpleBlobDetectorMs(image, args.repeats));
      pixel_pass.push_back(nir::TimePixelPassMs(image, args.repeats));
    }
    detections.emplace_back(default_detector->Detect(frame.left, rig.left),
                            default_detector->Detect(frame.right, rig.right));
  }

  // Recognition on the default detector's centres of the same frames.
  auto time_recognizer = [&](const std::string& name) {
    auto recognizer = nir::MakeRecognizer(name, rig, tools);
    std::vector<double> samples;
    std::size_t found = 0;
    for (int r = 0; r < args.repeats; ++r) {
      for (const auto& [left, right] : detections) {
        const auto start = std::chrono::steady_clock::now();
        found += recognizer->Recognize(left, right).tools.size();
        samples.push_back(ElapsedMs(start));
      }
    }
    return std::make_pair(Median(samples), static_cast<double>(found) / samples.size());
  };
  const auto [recognize_default, found_default] = time_recognizer("default");
  const auto [recognize_paper, found_paper] = time_recognizer("paper");

  // The whole stereo frame: both detections, recognition, pose.
  auto time_stereo_frame = [&](const std::string& detector, const std::string& recognizer) {
    nir::FrameProcessorOptions options;
    options.detector = detector;
    options.recognizer = recognizer;
    nir::FrameProcessor processor(rig, tools, options);
    std::vector<double> total, detect, recognize, pose;
    int visible = 0;
    for (int r = 0; r < args.repeats; ++r) {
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
  };
  const auto [frame_default, visible_default, breakdown_default] = time_stereo_frame("default", "default");
  const auto [frame_paper, visible_paper, breakdown_paper] = time_stereo_frame("paper", "paper");

  // Recognition against the number of tools (synthetic centres, the paper's Table 4 protocol: 4 loose
  // spheres), both recognizers where the paper's applies (its three tool types).
  nlohmann::json by_tools = nlohmann::json::object();
  for (int count : kToolCounts) {
    const auto timing_tools = nir::TimingTools(count);
    nir::TimingFrameOptions frame_options;
    frame_options.frames = args.timing_frames;
    const auto timing_frames = nir::MakeTimingFrames(rig, timing_tools, frame_options);
    nlohmann::json entry;
    auto recognizer = nir::MakeRecognizer("default", rig, timing_tools);
    const nir::TimingSummary summary = nir::TimeRecognizer(*recognizer, timing_frames, args.repeats);
    entry["default"] = summary.median_ms;
    entry["default_tools_found_per_frame"] = summary.tools_found_per_frame;
    if (count <= 3) {
      auto paper = nir::MakeRecognizer("paper", rig, timing_tools);
      const nir::TimingSummary paper_summary = nir::TimeRecognizer(*paper, timing_frames, args.repeats);
      entry["paper"] = paper_summary.median_ms;
      entry["paper_tools_found_per_frame"] = paper_summary.tools_found_per_frame;
    }
    by_tools[std::to_string(count)] = entry;
  }

  // The paper's recognition protocol (sec. 3.2) on synthetic centres (0.02 px noise): two of A, B, C
  // at random facing the rig, 1.2-1.8 m, clean and with 4 loose spheres and 3 glints per view; found
  // rate, wrong poses (wrong tool or tip > 2 mm off), marker and tip errors. The rendered version is
  // `nirtrack eval --experiment recognition`.
  nlohmann::json protocol = nlohmann::json::object();
  if (args.protocol_frames > 0) {
    const std::vector<nir::ToolDefinition> paper_tools = {nir::PaperTool('A'), nir::PaperTool('B'), nir::PaperTool('C')};
    for (const std::string recognizer : {"default", "paper"})
      for (const bool interference : {false, true}) {
        nir::RecognitionProtocolOptions options;
        options.frames = args.protocol_frames;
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
  }

  nlohmann::json out;
  out["scene"] = scene.source;
  out["frames"] = args.frames;
  out["image"] = fmt::format("{}x{}", rig.left.width(), rig.left.height());
  out["stages"]["render_stereo"] = {{"default", Median(render_ms)}};
  out["stages"]["detect_view"] = {{"default", Median(detect_default)},
                                  {"paper", Median(detect_paper)},
                                  {"simple_blob", Median(simple_blob)},
                                  {"pixel_pass", Median(pixel_pass)}};
  out["stages"]["recognize"] = {{"default", recognize_default}, {"paper", recognize_paper}};
  out["stages"]["stereo_frame"] = {{"default", frame_default}, {"paper", frame_paper}};
  out["stereo_frame_breakdown"] = {{"default", breakdown_default}, {"paper", breakdown_paper}};
  out["tools_visible_per_frame"] = {{"default", visible_default}, {"paper", visible_paper}};
  out["tools_recognized_per_frame"] = {{"default", found_default}, {"paper", found_paper}};
  out["recognize_by_tool_count"] = by_tools;
  if (!protocol.empty()) out["recognition_protocol"] = protocol;
  out["ratios"] = {{"paper_over_default_detect", Median(detect_paper) / Median(detect_default)},
                   {"default_detect_over_pixel_pass", Median(detect_default) / Median(pixel_pass)}};

  if (!args.skip_latency) {
    nir::StreamingLatencyOptions latency_options;
    latency_options.rate_hz = args.rate_hz;
    latency_options.clients = args.clients;
    latency_options.duration_s = args.latency_seconds;
    auto processor = std::make_shared<nir::FrameProcessor>(rig, tools);
    const nir::StreamingLatencyResult latency =
        nir::MeasureStreamingLatency(frames, nir::MakeFrameFunction(processor), tools, latency_options);
    out["latency"] = nir::StreamingLatencyToJson(latency);
    out["latency"]["p50_ms"] = latency.end_to_end.p50_ms;
    out["latency"]["p99_ms"] = latency.end_to_end.p99_ms;
  }

  if (args.json) {
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  const auto& s = out["stages"];
  std::cout << fmt::format("nirtrack bench: {} frames of {} ({}), medians in ms\n", args.frames,
                           out["image"].get<std::string>(), scene.source);
  std::cout << fmt::format("render stereo frame     {:8.3f}\n", s["render_stereo"]["default"].get<double>());
  std::cout << fmt::format("detect one view         default {:8.3f}  paper {:8.3f}  simple_blob {:8.3f}  pixel_pass {:8.3f}\n",
                           s["detect_view"]["default"].get<double>(), s["detect_view"]["paper"].get<double>(),
                           s["detect_view"]["simple_blob"].get<double>(), s["detect_view"]["pixel_pass"].get<double>());
  std::cout << fmt::format("  paper / default {:.1f}x; default / pixel pass {:.1f}x\n",
                           out["ratios"]["paper_over_default_detect"].get<double>(),
                           out["ratios"]["default_detect_over_pixel_pass"].get<double>());
  std::cout << fmt::format("recognize               default {:8.3f}  paper {:8.3f}\n", recognize_default, recognize_paper);
  std::cout << fmt::format("whole stereo frame      default {:8.3f}  paper {:8.3f}  (tools visible per frame {:.2f} / {:.2f})\n",
                           frame_default, frame_paper, visible_default, visible_paper);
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
  if (!protocol.empty()) {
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
  app.add_flag("--json", args->json, "Print one JSON object");
  return [args] { return RunBench(*args); };
});
