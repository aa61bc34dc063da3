// Recognition measurements, printed by Google Benchmark:
//  - BM_Recognize/<recognizer>/<tools>: recognition alone on synthetic detections with 4 loose spheres
//    (the paper's Table 4 protocol, 1/2/3 tools; and 10, 25 tools), same frames for both recognizers.
//  - BM_RecognizeWithAbsentTools/<present>: the default with A, B and C configured and only the first
//    <present> in the scene (4 loose spheres).
//  - BM_StereoFrame/<arm>/<tools>: the whole stereo frame on rendered images (Simulation's
//    StereoSimulator): both detections, recognition, pose. arm 0 = default pipeline, 1 = the paper's
//    (paper detector, paper recognizer, eq. 18-21).
//  - BM_Protocol/<recognizer>/<interference>: the recognition protocol on synthetic detections, 1000
//    frames (NIR_PROTOCOL_FRAMES overrides), interference 0 = none, 1 = 4 loose spheres + 3 glints per
//    view; counters: rate, wrong, marker and tip RMS / max.
//  - BM_RenderedProtocol/<recognizer>/<interference>: the same on rendered images through the default
//    detector (NIR_RENDERED_FRAMES frames, default 60; scene seeds from NIR_RENDERED_SEED, default 100;
//    NIR_RENDERED_DUMP=1 prints each miss, wrong pose and pose with a marker or tip over 0.5 mm off).
// Run: build/<dir>/Logic/Tracking/nir_tracking_benchmarks --benchmark_filter=... (docs/recognition.md).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "Testing/recognition_timing.h"
#include "Simulation/scene.h"
#include "Simulation/stereo_simulator.h"
#include "Tracking/frame_processor.h"
#include "Testing/recognition_protocol.h"

namespace nir {
namespace {

const char* RecognizerName(int64_t i) { return i == 0 ? "default" : (i == 1 ? "paper" : "paper-px"); }

int EnvInt(const char* name, int fallback) {
  const char* value = std::getenv(name);
  return value ? std::atoi(value) : fallback;
}

const std::vector<SyntheticFrame>& TimingFramesFor(int tools) {
  static std::map<int, std::vector<SyntheticFrame>> cache;
  auto it = cache.find(tools);
  if (it == cache.end()) {
    TimingFrameOptions options;
    options.frames = 50;
    options.loose_spheres = 4;
    it = cache.emplace(tools, MakeTimingFrames(PaperRig(), TimingTools(tools), options)).first;
  }
  return it->second;
}

// Recognizes the frames in turn; counter tools_found per frame.
void RecognizeInTurn(benchmark::State& state, const std::vector<SyntheticFrame>& frames, Recognizer& recognizer) {
  std::size_t i = 0;
  double found = 0;
  for (auto _ : state) {
    const SyntheticFrame& frame = frames[i++ % frames.size()];
    FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
    found += matches.tools.size();
    benchmark::DoNotOptimize(matches);
  }
  state.counters["tools_found"] = found / static_cast<double>(state.iterations());
}

void BM_Recognize(benchmark::State& state) {
  const int tools = static_cast<int>(state.range(1));
  auto recognizer = MakeRecognizer(RecognizerName(state.range(0)), PaperRig(), TimingTools(tools));
  RecognizeInTurn(state, TimingFramesFor(tools), *recognizer);
  state.SetLabel(RecognizerName(state.range(0)));
}
BENCHMARK(BM_Recognize)
    ->ArgsProduct({{0, 1}, {1, 2, 3, 10, 25}})
    ->Unit(benchmark::kMillisecond);

// As a tracker is usually configured: all three paper tools, of which only the first `present` are in
// the scene (with 4 loose spheres). The absent tools cost their search every frame (and the second,
// monocular seeding pass runs for them).
void BM_RecognizeWithAbsentTools(benchmark::State& state) {
  auto recognizer = MakeRecognizer("default", PaperRig(), TimingTools(3));
  RecognizeInTurn(state, TimingFramesFor(static_cast<int>(state.range(0))), *recognizer);
}
BENCHMARK(BM_RecognizeWithAbsentTools)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

// A scene of `tools` paper tools placed at random facing the rig and 4 loose spheres.
Scene ProtocolScene(const std::vector<std::string>& tools, int loose, bool glints, std::uint64_t seed,
                    int frames) {
  nlohmann::json motion = {{"type", "random_facing"}, {"centre", {215, 0, 1500}},
                           {"extent", {360, 300, 600}}, {"max_angle_deg", 50}};
  nlohmann::json scene = {{"rig", "paper"}, {"frames", frames}, {"frame_rate_hz", 10}, {"seed", static_cast<std::uint64_t>(seed)}};
  for (const auto& name : tools) scene["tools"].push_back({{"definition", name}, {"motion", motion}});
  nlohmann::json sphere_motion = {{"type", "random_facing"}, {"centre", {215, 0, 1500}},
                                  {"extent", {400, 350, 600}}};
  for (int s = 0; s < loose; ++s) scene["loose_spheres"].push_back({{"motion", sphere_motion}});
  if (glints)
    for (const auto& name : tools)
      scene["glints"].push_back({{"tool", name}, {"start", {0, 120, -10}}, {"end", {2, 150, -11}},
                                 {"width_mm", 1.5}, {"brightness", 1.5}});
  if (scene["tools"].is_null()) scene["tools"] = nlohmann::json::array();
  return ParseScene(scene, "", "benchmark scene");
}

void BM_StereoFrame(benchmark::State& state) {
  const bool paper = state.range(0) != 0;
  const int tool_count = static_cast<int>(state.range(1));
  static std::map<int, std::vector<SimulatedFrame>> cache;
  const std::vector<std::string> names = {"ToolA", "ToolB", "ToolC"};
  if (!cache.count(tool_count)) {
    StereoSimulator simulator(ProtocolScene({names.begin(), names.begin() + tool_count}, 4, false, 7, 10));
    for (int i = 0; i < 10; ++i) cache[tool_count].push_back(simulator.Render(i));
  }
  const auto& frames = cache[tool_count];
  FrameProcessorOptions options;
  options.detector = paper ? "paper" : "default";
  options.recognizer = paper ? "paper" : "default";
  options.pose.method = paper ? PoseMethod::kPaperFrame : PoseMethod::kRigidFit;
  std::vector<ToolDefinition> tools;
  for (int t = 0; t < tool_count; ++t) tools.push_back(PaperTool("ABC"[t]));
  FrameProcessor processor(PaperRig(), tools, options);
  std::size_t i = 0;
  double visible = 0, detect = 0, recognize = 0, pose = 0;
  for (auto _ : state) {
    const ProcessedFrame processed = processor.Process(frames[i++ % frames.size()].frame);
    for (const auto& t : processed.tracked.tools) visible += t.visible;
    detect += processed.timings.detect_left_ms + processed.timings.detect_right_ms;
    recognize += processed.timings.recognize_ms;
    pose += processed.timings.pose_ms;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["visible_tools"] = visible / n;
  state.counters["detect_ms"] = detect / n;
  state.counters["recognize_ms"] = recognize / n;
  state.counters["pose_ms"] = pose / n;
  state.SetLabel(paper ? "paper" : "default");
}
BENCHMARK(BM_StereoFrame)->ArgsProduct({{0, 1}, {1, 2, 3}})->Unit(benchmark::kMillisecond);

void Report(benchmark::State& state, const RecognitionProtocolResult& r) {
  state.counters["frames"] = r.frames;
  state.counters["visible"] = r.tool_frames_visible;
  state.counters["found"] = r.found;
  state.counters["rate_pct"] = 100.0 * r.rate();
  state.counters["all6_rate_pct"] = 100.0 * r.rate_all_markers();
  state.counters["wrong_id"] = r.wrong_identity;
  state.counters["wrong_tip"] = r.wrong_tip;
  state.counters["marker_rms_mm"] = r.marker_rms_mm;
  state.counters["marker_max_mm"] = r.marker_max_mm;
  state.counters["tip_rms_mm"] = r.tip_rms_mm;
  state.counters["tip_max_mm"] = r.tip_max_mm;
  state.counters["recognize_med_ms"] = r.recognize.median_ms;
}

void BM_Protocol(benchmark::State& state) {
  RecognitionProtocolOptions options;
  options.frames = EnvInt("NIR_PROTOCOL_FRAMES", 1000);
  options.recognizer = RecognizerName(state.range(0));
  if (state.range(0)) options.pose.method = PoseMethod::kPaperFrame;
  options.noise_px = EnvInt("NIR_PROTOCOL_NOISE_MPX", 20) / 1000.0;
  if (state.range(1)) {
    options.loose_spheres = 4;
    options.glints_per_view = 3;
  }
  RecognitionProtocolResult result;
  for (auto _ : state)
    result = RunRecognitionProtocol(PaperRig(), {PaperTool('A'), PaperTool('B'), PaperTool('C')}, options);
  Report(state, result);
  state.SetLabel(options.recognizer + (state.range(1) ? " +4 spheres +glints" : " clean"));
}
BENCHMARK(BM_Protocol)->ArgsProduct({{0, 1, 2}, {0, 1}})->Iterations(1)->Unit(benchmark::kMillisecond);

struct RenderedCounts : RecognitionProtocolResult {
  int tool_frames_detected5 = 0;  // >= 5 markers found by the detector in both views
};

// A detection within 0.5 px of the sphere's true centre.
bool Detected(const SphereViewTruth& truth, const ViewDetections& detections) {
  if (!truth.visible || !truth.centre_px) return false;
  for (const auto& d : detections.markers)
    if ((d.pixel - *truth.centre_px).norm() < 0.5) return true;
  return false;
}

// NIR_RENDERED_DUMP=1: a missed tool-frame, or a pose with its tip or a marker over 0.5 mm off: what
// the recognizer matched, and each marker's truth and what the detector made of it in each view (for
// finding what limits the rate and the accuracy).
void DumpToolFrame(const char* what, std::size_t pair, int frame_index, const ToolDefinition& tool, int k,
                   const SimulatedFrame& frame, const ProcessedFrame& processed, const ToolPose& out,
                   double tip_error) {
  std::fprintf(stderr, "%s pair %zu frame %d %s z %.0f tip_err %.3f predicted %.3f", what, pair,
               frame_index, tool.name.c_str(), frame.state.tracker_from_tool[k].translation().z(), tip_error,
               out.tip_error_mm);
  const ToolMatch* match = nullptr;
  for (const auto& m : processed.matches.tools)
    if (processed.tracked.tools[m.tool].name == tool.name) match = &m;
  if (!match) {
    std::fprintf(stderr, "  (not recognized)\n");
  } else {
    int both = 0, one = 0;
    for (const auto& m : match->markers) {
      both += m.point.has_value();
      one += m.ray.has_value();
    }
    std::fprintf(stderr, "  (recognized: %d markers in both views, %d in one)\n", both, one);
  }
  for (int m = 0; m < static_cast<int>(tool.markers.size()); ++m) {
    const int sphere = k * static_cast<int>(tool.markers.size()) + m;
    std::fprintf(stderr, "  A%d", m + 1);
    for (int side = 0; side < 2; ++side) {
      const SphereViewTruth& truth = side ? frame.right[sphere] : frame.left[sphere];
      const ViewDetections& detections = side ? processed.right : processed.left;
      std::fprintf(stderr, "  %s vis %d unocc %.2f", side ? "R" : "L", truth.visible, truth.unoccluded_fraction);
      if (!truth.centre_px) continue;
      double nearest = 1e9;
      for (const auto& d : detections.markers) nearest = std::min(nearest, (d.pixel - *truth.centre_px).norm());
      std::fprintf(stderr, " det %.2fpx", nearest);
      for (const auto& r : detections.rejected)
        if ((r.pixel - *truth.centre_px).norm() < 12) std::fprintf(stderr, " rej %s", ToString(r.reason));
    }
    if (m < static_cast<int>(out.markers.size()) && out.markers[m])
      std::fprintf(stderr, "  err %.3f", (*out.markers[m] - frame.state.tracker_from_tool[k] * tool.markers[m]).norm());
    std::fprintf(stderr, "\n");
  }
}

// Rendered images, default detector; two of the paper's tools per frame (the pairs AB, AC, BC in turn).
void BM_RenderedProtocol(benchmark::State& state) {
  // arm: 0 default; 1 paper recognizer (t_s in mm^2), 2 (t_s in px^2), both on the default detector;
  // 3 and 4 the same on the paper's detector.
  const int arm = static_cast<int>(state.range(0));
  const bool paper = arm != 0;
  const bool interference = state.range(1) != 0;
  const int frames = EnvInt("NIR_RENDERED_FRAMES", 60);
  const int seed = EnvInt("NIR_RENDERED_SEED", 100);
  const bool dump = EnvInt("NIR_RENDERED_DUMP", 0) != 0;
  RenderedCounts r;
  int found_detected5 = 0;
  for (auto _ : state) {
    r = {};
    double marker_sq = 0, tip_sq = 0;
    int marker_n = 0, tip_n = 0;
    found_detected5 = 0;
    const std::vector<std::vector<std::string>> pairs = {{"ToolA", "ToolB"}, {"ToolA", "ToolC"}, {"ToolB", "ToolC"}};
    const std::vector<ToolDefinition> tools = {PaperTool('A'), PaperTool('B'), PaperTool('C')};
    FrameProcessorOptions options;
    options.detector = arm >= 3 ? "paper" : "default";
    options.recognizer = arm == 0 ? "default" : (arm % 2 ? "paper" : "paper-px");
    options.pose.method = paper ? PoseMethod::kPaperFrame : PoseMethod::kRigidFit;
    FrameProcessor processor(PaperRig(), tools, options);
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      const int count = frames / 3;
      StereoSimulator simulator(ProtocolScene(pairs[p], interference ? 4 : 0, interference, seed + p, count));
      for (int i = 0; i < count; ++i) {
        const SimulatedFrame frame = simulator.Render(i);
        const ProcessedFrame processed = processor.Process(frame.frame);
        ++r.frames;
        for (std::size_t t = 0; t < tools.size(); ++t) {
          const ToolPose& out = processed.tracked.tools[t];
          int k = -1;  // the tool's index in the scene
          for (std::size_t j = 0; j < pairs[p].size(); ++j)
            if (pairs[p][j] == tools[t].name) k = static_cast<int>(j);
          if (k < 0) {
            if (dump && out.visible)
              std::fprintf(stderr, "WRONG pair %zu frame %d %s reported, not in the scene (predicted tip error %.3f)\n", p, i,
                           tools[t].name.c_str(), out.tip_error_mm);
            r.wrong_identity += out.visible;
            continue;
          }
          const ToolPose* truth_by_name = &frame.truth.tools[k];
          for (const auto& tp : frame.truth.tools)
            if (tp.name == tools[t].name) truth_by_name = &tp;
          const ToolPose& truth = *truth_by_name;
          const Eigen::Isometry3d& true_pose = frame.state.tracker_from_tool[k];
          int seen = 0, detected = 0;
          for (const auto& m : truth.markers) seen += m.has_value();
          for (int m = 0; m < 6; ++m) {
            const int sphere = k * 6 + m;  // tool markers first, in scene order
            detected += Detected(frame.left[sphere], processed.left) &&
                        Detected(frame.right[sphere], processed.right);
          }
          const bool all = seen == 6;
          r.tool_frames_detected5 += detected >= 5;
          r.tool_frames_visible += truth.visible;
          r.tool_frames_all_markers += truth.visible && all;
          if (!out.visible) {
            if (dump && truth.visible) DumpToolFrame("MISS", p, i, tools[t], k, frame, processed, out, -1);
            continue;
          }
          const double tip = (*out.tip - true_pose * *tools[t].tip).norm();
          tip_sq += tip * tip;
          ++tip_n;
          r.tip_max_mm = std::max(r.tip_max_mm, tip);
          double worst_marker = 0.0;
          for (std::size_t m = 0; m < out.markers.size(); ++m)
            if (out.markers[m]) {
              const double e = (*out.markers[m] - true_pose * tools[t].markers[m]).norm();
              marker_sq += e * e;
              ++marker_n;
              worst_marker = std::max(worst_marker, e);
            }
          r.marker_max_mm = std::max(r.marker_max_mm, worst_marker);
          if (dump && (tip > 0.5 || worst_marker > 0.5))
            DumpToolFrame("LARGE", p, i, tools[t], k, frame, processed, out, tip);
          if (tip > 2.0) {
            ++r.wrong_tip;
            continue;
          }
          r.found += truth.visible;
          r.found_all_markers += truth.visible && all;
          found_detected5 += detected >= 5;
        }
      }
    }
    r.marker_rms_mm = marker_n ? std::sqrt(marker_sq / marker_n) : 0;
    r.tip_rms_mm = tip_n ? std::sqrt(tip_sq / tip_n) : 0;
  }
  Report(state, r);
  state.counters["detected5"] = r.tool_frames_detected5;
  state.counters["detected5_rate_pct"] =
      r.tool_frames_detected5 ? 100.0 * found_detected5 / r.tool_frames_detected5 : 0.0;
  const char* labels[] = {"default", "paper mm2", "paper px2", "paper det + paper mm2", "paper det + paper px2"};
  state.SetLabel(std::string(labels[arm]) + (interference ? " +4 spheres +glints" : " clean"));
}
BENCHMARK(BM_RenderedProtocol)->ArgsProduct({{0, 1, 2, 3, 4}, {0, 1}})->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace nir
