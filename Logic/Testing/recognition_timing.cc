// Timing of the recognizers on synthetic detections; placements as in the paper's sec. 3.2 protocol
// (tools facing the rig at random, loose interfering spheres).
#include "Testing/recognition_timing.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include "Testing/random_draws.h"

namespace nir {

std::vector<ToolDefinition> TimingTools(int count) {
  std::vector<ToolDefinition> tools;
  for (char type : {'A', 'B', 'C'})
    if (static_cast<int>(tools.size()) < count) tools.push_back(PaperTool(type));
  std::mt19937 rng(20220517);
  std::uniform_real_distribution<double> xy(-70.0, 70.0), z(-8.0, 8.0);
  while (static_cast<int>(tools.size()) < count) {
    ToolDefinition tool;
    const int index = static_cast<int>(tools.size());
    tool.name = (index < 10 ? "Gen0" : "Gen") + std::to_string(index);
    tool.facing = Eigen::Vector3d::UnitZ();
    tool.min_visible_markers = 4;
    while (tool.markers.size() < 6) {
      const double pz = z(rng);  // drawn last coordinate first (random_draws.h)
      const double py = xy(rng);
      const double px = xy(rng);
      const Eigen::Vector3d p(px, py, pz);
      bool far = p.head<2>().norm() < 75.0;
      for (const auto& q : tool.markers) far = far && (p - q).norm() >= 20.0;
      if (far) tool.markers.push_back(p);
    }
    tools.push_back(tool);
  }
  return tools;
}

namespace {

std::vector<Eigen::Vector2d> Projections(const StereoRig& rig, const ToolDefinition& tool,
                                         const Eigen::Isometry3d& tracker_from_tool) {
  std::vector<Eigen::Vector2d> pixels;
  for (const auto& m : tool.markers) {
    const Eigen::Vector3d p = tracker_from_tool * m;
    if (auto l = rig.left.Project(p, -1e4)) pixels.push_back(*l);
    if (auto r = rig.right.Project(rig.right_from_left * p, -1e4))
      pixels.push_back(*r + Eigen::Vector2d(1e5, 0));  // keep the views apart
  }
  return pixels;
}

}  // namespace

std::vector<SyntheticFrame> MakeTimingFrames(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                                             const TimingFrameOptions& options) {
  std::mt19937 rng(options.seed);
  std::vector<SyntheticFrame> frames;
  SyntheticOptions synthetic;
  synthetic.noise_px = options.noise_px;
  synthetic.glints_per_view = options.glints_per_view;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int f = 0; f < options.frames; ++f) {
    SyntheticScene scene;
    scene.tracker_from_tool.assign(tools.size(), std::nullopt);
    std::vector<Eigen::Vector2d> taken;
    double max_depth = options.max_depth_mm;
    for (std::size_t t = 0; t < tools.size(); ++t) {
      for (int attempt = 0; attempt < 400; ++attempt) {
        if (attempt && attempt % 100 == 0) max_depth += 300.0;  // crowded: use more depth
        const Eigen::Isometry3d tracker_from_tool = RandomFacingPose(rig, tools[t], options.min_depth_mm, max_depth,
                                                        options.max_angle_deg, rng);
        if (!ToolInBothImages(rig, tools[t], tracker_from_tool, 20.0)) continue;
        const auto pixels = Projections(rig, tools[t], tracker_from_tool);
        bool clear = true;
        for (const auto& p : pixels)
          for (const auto& q : taken) clear = clear && (p - q).norm() > 30.0;
        if (!clear) continue;
        taken.insert(taken.end(), pixels.begin(), pixels.end());
        scene.tracker_from_tool[t] = tracker_from_tool;
        break;
      }
    }
    for (int s = 0; s < options.loose_spheres; ++s) {
      const double z = options.min_depth_mm + unit(rng) * (options.max_depth_mm - options.min_depth_mm);
      const Eigen::Vector2d draw = testing::DrawVector2(unit, rng);
      const auto normalized =
          rig.left.PixelToNormalized(Eigen::Vector2d(draw.x() * rig.left.width(), draw.y() * rig.left.height()));
      if (normalized) scene.loose_spheres.push_back(z * normalized->homogeneous());
    }
    frames.push_back(MakeSyntheticFrame(rig, tools, scene, synthetic, rng));
  }
  return frames;
}

TimingSummary Summarize(std::vector<double> samples) {
  TimingSummary summary;
  summary.samples = static_cast<int>(samples.size());
  if (samples.empty()) return summary;
  std::sort(samples.begin(), samples.end());
  auto quantile = [&](double q) {
    return samples[std::min(samples.size() - 1, static_cast<std::size_t>(q * (samples.size() - 1) + 0.5))];
  };
  summary.median_ms = quantile(0.5);
  summary.p90_ms = quantile(0.9);
  summary.max_ms = samples.back();
  summary.mean_ms = std::accumulate(samples.begin(), samples.end(), 0.0) / samples.size();
  return summary;
}

TimingSummary TimeRecognizer(Recognizer& recognizer, const std::vector<SyntheticFrame>& frames,
                             int repetitions) {
  std::vector<double> samples;
  double found = 0.0;
  for (int r = 0; r < repetitions; ++r)
    for (const SyntheticFrame& frame : frames) {
      const auto start = std::chrono::steady_clock::now();
      const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
      samples.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
      found += static_cast<double>(matches.tools.size());
    }
  TimingSummary summary = Summarize(samples);
  summary.tools_found_per_frame = samples.empty() ? 0.0 : found / samples.size();
  return summary;
}

}  // namespace nir
