// Experiment 2, stability (paper sec. 3.3, Fig. 10: the tip held still at 8 positions, 100 frames each;
// RMS X 0.040, Y 0.025, Z 0.128 mm). Each frame is a fresh exposure of the same scene (new shot and
// read noise), so the spread of the reported tip is the pipeline's jitter under that noise. RMS per
// axis about the position's mean, then pooled over positions as sqrt(mean variance).
#include <cmath>

#include <nlohmann/json.hpp>

#include "Evaluation/experiments.h"
#include "Evaluation/pose_sampling.h"
#include "Simulation/stereo_simulator.h"

namespace nir {

StabilityResult RunStabilityExperiment(const ExperimentSetup& setup, int positions,
                                       int frames_per_position) {
  const std::vector<ToolDefinition> tools = {PaperTool('A')};
  PlacementLimits limits;
  limits.max_facing_angle_deg = 30.0;
  std::uint64_t rng = MixSeed(setup.seed, 201);
  std::vector<Eigen::Isometry3d> placements;
  for (int p = 0; p < positions; ++p) {
    auto pose = SampleToolPlacement(setup.true_rig, tools[0], limits, rng);
    if (!pose) throw std::runtime_error("stability: the rig cannot see the tool at 1.2-1.8 m");
    placements.push_back(*pose);
  }
  std::vector<std::vector<Eigen::Isometry3d>> poses(1);
  for (int p = 0; p < positions; ++p)
    for (int f = 0; f < frames_per_position; ++f) poses[0].push_back(placements[p]);
  StereoSimulator simulator(MakeReplayScene(setup, tools, poses, {}, MixSeed(setup.seed, 202)));
  std::vector<EvaluationArm> arms =
      MakeArms({"default", "paper", "centroid"}, setup.true_rig, setup.calibrated_rig, tools);

  StabilityResult result;
  result.positions = positions;
  result.frames_per_position = frames_per_position;
  result.arms.resize(arms.size());
  for (std::size_t a = 0; a < arms.size(); ++a) {
    result.arms[a].key = arms[a].key();
    result.arms[a].label = arms[a].label();
  }
  for (int p = 0; p < positions; ++p) {
    std::vector<std::vector<std::vector<double>>> tips(arms.size(), std::vector<std::vector<double>>(3));
    for (int f = 0; f < frames_per_position; ++f) {
      const SimulatedFrame frame = simulator.Render(static_cast<std::int64_t>(p) * frames_per_position + f);
      for (std::size_t a = 0; a < arms.size(); ++a) {
        const TrackedFrame tracked = arms[a].Track(frame.frame);
        const ToolPose& pose = tracked.tools[0];
        if (!pose.visible || !pose.tip) continue;
        for (int axis = 0; axis < 3; ++axis) tips[a][axis].push_back((*pose.tip)[axis]);
      }
    }
    const Eigen::Vector3d true_tip = placements[p] * *tools[0].tip;
    for (std::size_t a = 0; a < arms.size(); ++a) {
      StabilityPosition position;
      position.tip = true_tip;
      position.distance_mm = (true_tip - RigCentre(setup.true_rig)).norm();
      position.frames_tracked = static_cast<int>(tips[a][0].size());
      for (int axis = 0; axis < 3; ++axis) position.rms_mm[axis] = RmsAboutMean(tips[a][axis]);
      result.arms[a].positions.push_back(position);
      result.arms[a].frames_total += frames_per_position;
      result.arms[a].frames_tracked += position.frames_tracked;
    }
    if (setup.progress)
      setup.progress("stability: position " + std::to_string(p + 1) + "/" + std::to_string(positions));
  }
  for (auto& arm : result.arms) {
    Eigen::Vector3d variance = Eigen::Vector3d::Zero();
    int counted = 0;
    for (const auto& position : arm.positions) {
      if (position.frames_tracked < 2) continue;
      variance += position.rms_mm.cwiseProduct(position.rms_mm);
      ++counted;
    }
    if (counted) arm.rms_mm = (variance / counted).cwiseSqrt();
  }
  return result;
}

nlohmann::json ToJson(const StabilityResult& r) {
  nlohmann::json arms = nlohmann::json::object();
  for (const auto& arm : r.arms) {
    nlohmann::json positions = nlohmann::json::array();
    for (const auto& p : arm.positions)
      positions.push_back({{"tip_mm", {p.tip.x(), p.tip.y(), p.tip.z()}},
                           {"distance_mm", p.distance_mm},
                           {"frames_tracked", p.frames_tracked},
                           {"rms_mm", {p.rms_mm.x(), p.rms_mm.y(), p.rms_mm.z()}}});
    arms[arm.key] = {{"label", arm.label},
                     {"rms_mm", {arm.rms_mm.x(), arm.rms_mm.y(), arm.rms_mm.z()}},
                     {"frames_total", arm.frames_total},
                     {"frames_tracked", arm.frames_tracked},
                     {"positions", positions}};
  }
  return {{"positions", r.positions},
          {"frames_per_position", r.frames_per_position},
          {"paper_rms_mm", {0.040, 0.025, 0.128}},
          {"arms", arms}};
}

}  // namespace nir
