// nirtrack bench: the pipeline stages timed side by side on the same rendered frames, in one run
// (docs/interfaces.md). Medians over frames; ratios between columns are what to compare, since absolute
// times on a shared machine are noisy. Each step below is one function; RunBench runs them in order and
// prints the figures as text, JSON or the Markdown table that docs/results/bench.md holds.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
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
#include "Testing/moving_frames.h"
#include "Testing/recognition_protocol.h"
#include "Testing/tracking_timing.h"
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
  int full_search_every = 20;         // tracking mode's period
  std::string high_resolution = "2448x2048";  // the bench scene again at this size ("" to skip)
  int mode_frames = 400;              // synthetic moving frames per tool count (full vs tracking)
  int strays = 50;                    // loose spheres in those frames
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
                                                           const std::vector<nir::StereoFrame>& frames, int repeats,
                                                           int full_search_every = 1) {
  nir::FrameProcessorOptions options;
  options.detector = detector;
  options.recognizer = recognizer;
  options.full_search_every = full_search_every;
  nir::FrameProcessor processor(rig, tools, options);
  std::vector<double> total, detect, recognize, pose;
  int visible = 0, windowed = 0;
  double detected_fraction = 0.0;
  for (int r = 0; r < repeats; ++r) {
    for (const auto& frame : frames) {
      const nir::ProcessedFrame processed = processor.Process(frame);
      total.push_back(processed.timings.total_ms);
      detect.push_back(processed.timings.detect_left_ms + processed.timings.detect_right_ms);
      recognize.push_back(processed.timings.recognize_ms);
      pose.push_back(processed.timings.pose_ms);
      for (const auto& t : processed.tracked.tools) visible += t.visible;
      windowed += !processed.whole_image_detected;
      detected_fraction += processed.detected_fraction;
    }
  }
  nlohmann::json breakdown = {{"detect_both_views", Median(detect)}, {"recognize", Median(recognize)},
                              {"pose", Median(pose)},
                              {"windowed_frames_pct", 100.0 * windowed / std::max<std::size_t>(total.size(), 1)},
                              {"detected_pixels_pct", 100.0 * detected_fraction / std::max<std::size_t>(total.size(), 1)}};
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
                              const std::vector<nir::StereoFrame>& frames, int full_search_every) {
  nir::StreamingLatencyOptions latency_options;
  latency_options.rate_hz = args.rate_hz;
  latency_options.clients = args.clients;
  latency_options.duration_s = args.latency_seconds;
  nir::FrameProcessorOptions processor_options;
  processor_options.full_search_every = full_search_every;
  auto processor = std::make_shared<nir::FrameProcessor>(rig, tools, processor_options);
  const nir::StreamingLatencyResult latency =
      nir::MeasureStreamingLatency(frames, nir::MakeFrameFunction(processor), tools, latency_options);
  nlohmann::json out = nir::StreamingLatencyToJson(latency);
  out["p50_ms"] = latency.end_to_end.p50_ms;
  out["p99_ms"] = latency.end_to_end.p99_ms;
  return out;
}

// The scene seen by cameras of another size with the same field of view: focal length and principal
// point scaled by the smaller of the two size ratios, the lens (in normalized coordinates) unchanged.
nir::Scene ScaledScene(nir::Scene scene, int width, int height) {
  auto scale = [&](const nir::CameraModel& camera) {
    const double s = std::min(static_cast<double>(width) / camera.width(), static_cast<double>(height) / camera.height());
    Eigen::Matrix3d k = camera.camera_matrix();
    k.topRows<2>() *= s;
    k(0, 2) += 0.5 * (width - s * camera.width());
    k(1, 2) += 0.5 * (height - s * camera.height());
    return nir::CameraModel(k, camera.distortion(), width, height);
  };
  scene.rig.left = scale(scene.rig.left);
  scene.rig.right = scale(scene.rig.right);
  return scene;
}

// The rendered bench scene at one size, both recognition modes: detection, pixel pass and the whole
// stereo frame with its stages, in ms; the caller divides by pixel_pass for pixel passes.
nlohmann::json TimeBothModes(const nir::Scene& scene, int frame_count, int repeats, int full_search_every) {
  std::vector<nir::ToolDefinition> tools;
  for (const auto& t : scene.tools) tools.push_back(t.definition);
  const RenderedFrames rendered = RenderFrames(scene, frame_count);
  const auto detector = nir::MakeMarkerDetector("default");
  std::vector<double> detect, pass;
  for (const auto& frame : rendered.frames)
    for (int view = 0; view < 2; ++view) {
      const cv::Mat& image = view == 0 ? frame.left : frame.right;
      detect.push_back(nir::TimeDetectorMs(*detector, image, view == 0 ? scene.rig.left : scene.rig.right, repeats));
      pass.push_back(nir::TimePixelPassMs(image, repeats));
    }
  nlohmann::json out;
  out["image"] = fmt::format("{}x{}", scene.rig.left.width(), scene.rig.left.height());
  out["detect_view"] = Median(detect);
  out["pixel_pass"] = Median(pass);
  for (const int period : {1, full_search_every}) {
    const auto [total, visible, breakdown] = TimeStereoFrame("default", "default", scene.rig, tools, rendered.frames, repeats, period);
    nlohmann::json& mode = out[period == 1 ? "full" : "tracking"];
    mode = breakdown;
    mode["stereo_frame"] = total;
    mode["tools_visible_per_frame"] = visible;
  }
  return out;
}

nlohmann::json ModeComparisonToJson(const nir::ModeComparison& c) {
  auto figures = [](const nir::ModeFigures& f) {
    return nlohmann::json{{"median_ms", f.recognize.median_ms}, {"p90_ms", f.recognize.p90_ms},
                          {"found_pct", 100.0 * f.rate()},     {"tool_frames_visible", f.tool_frames_visible},
                          {"wrong", f.wrong},                  {"tip_rms_mm", f.tip_rms_mm}};
  };
  return {{"full", figures(c.full)},       {"tracking", figures(c.tracking)},
          {"frames", c.frames},            {"full_searches", c.full_searches},
          {"inconsistencies", c.inconsistencies}, {"inconsistency_reasons", c.reasons},
          {"tools_lost", c.tools_lost},
          {"frames_differing", c.frames_differing},
          {"frames_with_more_markers", c.frames_with_more_markers},
          {"tip_rms_between_mm", c.tip_rms_between_mm}};
}

constexpr int kModeToolCounts[] = {3, 10, 25};

// Full search against tracking mode on synthetic detections of moving tools (1 m/s, 180 deg/s, 210 Hz):
// 3, 10 and 25 tools with `strays` loose spheres; the protocol's placements (2 of A, B, C, 4 loose
// spheres and 3 glints per view, 10 frames each); a tool crossing the view.
nlohmann::json CompareModes(const nir::StereoRig& rig, const BenchArguments& args) {
  nir::TrackingModeOptions tracking;
  tracking.full_search_every = args.full_search_every;
  nlohmann::json out;
  for (int count : kModeToolCounts) {
    const auto tools = nir::TimingTools(count);
    nir::MotionOptions motion;
    motion.frames = args.mode_frames;
    motion.frames_per_placement = 100;
    motion.loose_spheres = args.strays;
    out["by_tool_count"][std::to_string(count)] =
        ModeComparisonToJson(nir::CompareRecognitionModes(rig, tools, nir::MakeMovingFrames(rig, tools, motion), tracking, args.repeats));
  }
  const std::vector<nir::ToolDefinition> paper_tools = {nir::PaperTool('A'), nir::PaperTool('B'), nir::PaperTool('C')};
  nir::MotionOptions protocol;
  protocol.frames = std::max(10, args.protocol_frames);
  protocol.frames_per_placement = 10;
  protocol.tools_per_placement = 2;
  protocol.glints_per_view = 3;
  out["protocol_moving"] =
      ModeComparisonToJson(nir::CompareRecognitionModes(rig, paper_tools, nir::MakeMovingFrames(rig, paper_tools, protocol), tracking, 1));
  nir::MotionOptions crossing;
  const auto frames = nir::MakeCrossingFrames(rig, paper_tools, 2, crossing);
  const nir::CrossingFigures c = nir::CompareCrossing(rig, paper_tools, 2, frames, tracking);
  out["crossing"] = {{"frames", frames.size()},
                     {"first_visible", c.first_visible},
                     {"first_full", c.first_full},
                     {"first_tracking", c.first_tracking},
                     {"last_visible", c.last_visible},
                     {"last_full", c.last_full},
                     {"last_tracking", c.last_tracking},
                     {"reported_not_visible_full", c.reported_not_visible_full},
                     {"reported_not_visible_tracking", c.reported_not_visible_tracking}};
  return out;
}

// The two modes' tables (Markdown or aligned text): the rendered scene at each size, in ms and pixel
// passes of its own size; recognition by tool count; the moving protocol; the crossing tool.
void PrintModes(const nlohmann::json& out, const BenchArguments& args, bool markdown) {
  const std::string bar = markdown ? " | " : "  ";
  auto row = [&](std::vector<std::string> cells) {
    std::string line = markdown ? "| " : "  ";
    for (std::size_t i = 0; i < cells.size(); ++i) line += (i ? bar : "") + cells[i];
    std::cout << line << (markdown ? " |" : "") << "\n";
  };
  auto header = [&](std::vector<std::string> cells) {
    row(cells);
    if (markdown) {
      std::string line = "|";
      for (std::size_t i = 0; i < cells.size(); ++i) line += "---|";
      std::cout << line << "\n";
    }
  };
  const auto& sizes = out["modes_rendered"];
  std::cout << fmt::format("\nBoth recognition modes on the rendered bench scene (tracking: a full search at least every {} frames), "
                           "ms and pixel passes (one pass over that size's view = {}):\n\n",
                           args.full_search_every, markdown ? "1.0" : "1");
  std::vector<std::string> head = {"stage"};
  for (const auto& size : sizes) {
    const std::string image = size["image"].get<std::string>();
    for (const char* mode : {"full", "tracking"}) {
      head.push_back(fmt::format("{} {} ms", image, mode));
      head.push_back("px passes");
    }
  }
  header(head);
  auto stage_row = [&](const std::string& name, auto value_of) {
    std::vector<std::string> cells = {name};
    for (const auto& size : sizes) {
      const double pass = size["pixel_pass"].get<double>();
      for (const char* mode : {"full", "tracking"}) {
        const double v = value_of(size, std::string(mode));
        cells.push_back(fmt::format("{:.3f}", v));
        cells.push_back(fmt::format("{:.2f}", v / pass));
      }
    }
    row(cells);
  };
  stage_row("pixel pass (one view)", [](const nlohmann::json& z, const std::string&) { return z["pixel_pass"].get<double>(); });
  stage_row("detect one view", [](const nlohmann::json& z, const std::string&) { return z["detect_view"].get<double>(); });
  for (const char* stage : {"stereo_frame", "detect_both_views", "recognize", "pose"})
    stage_row(std::string(stage) == "stereo_frame" ? "whole stereo frame" : fmt::format("{}of which {}", markdown ? "&nbsp; " : "  ", stage),
              [&](const nlohmann::json& z, const std::string& mode) { return z[mode][stage].get<double>(); });
  {
    std::vector<std::string> cells = {"tools visible per frame"};
    for (const auto& size : sizes)
      for (const char* mode : {"full", "tracking"}) {
        cells.push_back(fmt::format("{:.2f}", size[mode]["tools_visible_per_frame"].get<double>()));
        cells.push_back("-");
      }
    row(cells);
  }
  for (const auto& size : sizes)
    std::cout << fmt::format("\nTracking mode at {}: {:.1f} % of the frames detected only in windows around the tracked tools; "
                             "{:.1f} % of the pixels detected per frame on average (full search: 100 %).",
                             size["image"].get<std::string>(), size["tracking"]["windowed_frames_pct"].get<double>(),
                             size["tracking"]["detected_pixels_pct"].get<double>());
  std::cout << "\n";
  if (sizes.size() == 2) {
    const double ratio = sizes[1]["tracking"]["stereo_frame"].get<double>() / sizes[0]["tracking"]["stereo_frame"].get<double>();
    const double pixels = sizes[1]["pixel_pass"].get<double>() / sizes[0]["pixel_pass"].get<double>();
    std::cout << fmt::format("\nWhole stereo frame in tracking mode, {} over {}: {:.2f}x the time (pixel pass: {:.2f}x).\n",
                             sizes[1]["image"].get<std::string>(), sizes[0]["image"].get<std::string>(), ratio, pixels);
  }
  const auto& modes = out["modes_synthetic"];
  const double pass = sizes[0]["pixel_pass"].get<double>();
  std::cout << fmt::format("\nRecognition, full search against tracking mode, on synthetic centres of moving tools (1 m/s, 180 deg/s, "
                           "210 Hz, {} loose spheres, 0.02 px; {} frames, new placements every 100); ms, and pixel passes of one {} view; "
                           "poses as the tracker reports them; wrong = more than 2 mm off (tip, else farthest marker) or not there; "
                           "frames differing: of which only by markers tracking mode matched in both views and the full search did not:\n\n",
                           args.strays, args.mode_frames, sizes[0]["image"].get<std::string>());
  header({"tools", "full ms", "tracking ms", "tracking px passes", "found % full / tracking", "wrong full / tracking",
          "tip RMS mm full / tracking", "tip RMS between mm", "full searches", "frames differing"});
  auto comparison_row = [&](const std::string& name, const nlohmann::json& c) {
    row({name, fmt::format("{:.3f}", c["full"]["median_ms"].get<double>()), fmt::format("{:.3f}", c["tracking"]["median_ms"].get<double>()),
         fmt::format("{:.2f}", c["tracking"]["median_ms"].get<double>() / pass),
         fmt::format("{:.2f} / {:.2f}", c["full"]["found_pct"].get<double>(), c["tracking"]["found_pct"].get<double>()),
         fmt::format("{} / {}", c["full"]["wrong"].get<int>(), c["tracking"]["wrong"].get<int>()),
         fmt::format("{:.3f} / {:.3f}", c["full"]["tip_rms_mm"].get<double>(), c["tracking"]["tip_rms_mm"].get<double>()),
         fmt::format("{:.4f}", c["tip_rms_between_mm"].get<double>()),
         fmt::format("{} of {}", c["full_searches"].get<int>(), c["frames"].get<int>()),
         fmt::format("{} (of which more markers {})", c["frames_differing"].get<int>(), c["frames_with_more_markers"].get<int>())});
  };
  for (int count : kModeToolCounts) comparison_row(std::to_string(count), modes["by_tool_count"][std::to_string(count)]);
  comparison_row("protocol: 2 of A, B, C, +4 spheres +3 glints, 10 frames per placement", modes["protocol_moving"]);
  std::cout << "\nWhy tracking mode searched fully, besides every " << args.full_search_every << "th frame and frames with nothing tracked:";
  for (int count : kModeToolCounts)
    std::cout << fmt::format(" {} tools: {};", count, modes["by_tool_count"][std::to_string(count)]["inconsistency_reasons"].dump());
  std::cout << fmt::format(" protocol: {}.\n", modes["protocol_moving"]["inconsistency_reasons"].dump());
  std::cout << "Tools lost on guided frames (not borne out, searched for among the unexplained detections):";
  for (int count : kModeToolCounts)
    std::cout << fmt::format(" {} tools: {};", count, modes["by_tool_count"][std::to_string(count)]["tools_lost"].get<int>());
  std::cout << fmt::format(" protocol: {}.\n", modes["protocol_moving"]["tools_lost"].get<int>());
  const auto& c = modes["crossing"];
  std::cout << fmt::format("\nToolC crossing the view at 1 m/s past A and B ({} frames at 210 Hz): in view (its minimum in both views) "
                           "frames {}-{}; full search reports it {}-{}, tracking mode {}-{}; reported while not in view: "
                           "full {}, tracking {}.\n",
                           c["frames"].get<int>(), c["first_visible"].get<int>(), c["last_visible"].get<int>(),
                           c["first_full"].get<int>(), c["last_full"].get<int>(), c["first_tracking"].get<int>(),
                           c["last_tracking"].get<int>(), c["reported_not_visible_full"].get<int>(),
                           c["reported_not_visible_tracking"].get<int>());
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
  PrintModes(out, args, false);
}

// The same figures as Markdown tables, for docs/results/bench.md (generated, not edited by hand).
void PrintMarkdown(const nlohmann::json& out, const BenchArguments& args, const std::string& scene_source) {
  const auto& s = out["stages"];
  const auto& b = out["stereo_frame_breakdown"];
  std::cout << fmt::format("Generated by `nirtrack bench --markdown --frames {} --repeats {} --protocol-frames {}{} "
                           "--full-search-every {} --mode-frames {} --strays {}{}`: {} "
                           "frames of {} ({}), medians in ms on one core. The first tables are the full search (the "
                           "default recognizer every frame); both modes side by side follow.\n\n",
                           args.frames, args.repeats, args.protocol_frames,
                           args.skip_latency ? " --no-latency" : fmt::format(" --latency-seconds {:g}", args.latency_seconds),
                           args.full_search_every, args.mode_frames, args.strays,
                           args.high_resolution == "2448x2048" ? "" : fmt::format(" --high-resolution '{}'", args.high_resolution),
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
    std::cout << fmt::format("\nEnd-to-end latency (frame available -> TRANSFORM written), tracking mode, at {:.0f} Hz, {} clients: "
                             "p50 {:.3f} ms, p99 {:.3f} ms.\n",
                             args.rate_hz, args.clients, out["latency"]["p50_ms"].get<double>(),
                             out["latency"]["p99_ms"].get<double>());
  }
  PrintModes(out, args, true);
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
  if (!args.skip_latency) out["latency"] = MeasureLatency(args, rig, tools, frames, args.full_search_every);
  out["modes_rendered"] = nlohmann::json::array({TimeBothModes(scene, args.frames, args.repeats, args.full_search_every)});
  if (!args.high_resolution.empty()) {
    int width = 0, height = 0;
    if (std::sscanf(args.high_resolution.c_str(), "%dx%d", &width, &height) != 2 || width < 64 || height < 64)
      throw std::invalid_argument("--high-resolution must be WIDTHxHEIGHT, e.g. 2448x2048 (got '" + args.high_resolution + "')");
    out["modes_rendered"].push_back(TimeBothModes(ScaledScene(scene, width, height), args.frames, args.repeats, args.full_search_every));
  }
  out["full_search_every"] = args.full_search_every;
  out["modes_synthetic"] = CompareModes(rig, args);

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
  app.add_option("--full-search-every", args->full_search_every,
                 "Tracking mode: a full search at least every N frames (1: every frame)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--high-resolution", args->high_resolution,
                 "The bench scene again at WIDTHxHEIGHT with the same field of view (\"\": skip)")
      ->capture_default_str();
  app.add_option("--mode-frames", args->mode_frames, "Synthetic moving frames per tool count (full vs tracking)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--strays", args->strays, "Loose spheres in those frames")->capture_default_str()->check(CLI::NonNegativeNumber);
  auto* json = app.add_flag("--json", args->json, "Print one JSON object");
  app.add_flag("--markdown", args->markdown, "Print the figures as Markdown tables (docs/results/bench.md)")
      ->excludes(json);
  return [args] { return RunBench(*args); };
});
