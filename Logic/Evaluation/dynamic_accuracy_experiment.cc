// Experiment 4, dynamic accuracy (paper sec. 3.4, Table 6: the distances D16, D14, D24 between the
// reconstructed markers A1-A6, A1-A4, A2-A4 over 100 random poses at 1.2-1.8 m; RMSE 0.618 / 0.521 /
// 0.577 mm, MAE 0.525 / 0.410 / 0.462 mm). The true distances are the tool definition's. Reported: RMSE,
// MAE, the true maximum |error| and the mean signed error (the paper's "max error"
// column is below its RMSE for D16 and D14, so it is probably a mean signed error).
#include <cmath>

#include <nlohmann/json.hpp>

#include "Evaluation/experiments.h"
#include "Evaluation/pose_sampling.h"
#include "Simulation/stereo_simulator.h"

namespace nir {
namespace {
// Marker index pairs (0-based): A1-A6, A1-A4, A2-A4.
constexpr int kPairs[3][2] = {{0, 5}, {0, 3}, {1, 3}};
}  // namespace

DynamicResult RunDynamicAccuracyExperiment(const ExperimentSetup& setup, int pose_count) {
  const std::vector<ToolDefinition> tools = {PaperTool('A')};
  PlacementLimits limits;
  limits.max_facing_angle_deg = 50.0;
  std::uint64_t rng = MixSeed(setup.seed, 401);
  std::vector<std::vector<Eigen::Isometry3d>> poses(1);
  for (int i = 0; i < pose_count; ++i) {
    auto pose = SampleToolPlacement(setup.true_rig, tools[0], limits, rng);
    if (!pose) throw std::runtime_error("dynamic accuracy: the rig cannot see the tool at 1.2-1.8 m");
    poses[0].push_back(*pose);
  }
  StereoSimulator simulator(MakeReplayScene(setup, tools, poses, {}, MixSeed(setup.seed, 402)));
  std::vector<EvaluationArm> arms =
      MakeArms({"default", "paper"}, setup.true_rig, setup.calibrated_rig, tools);
  DynamicResult result;
  result.poses = pose_count;
  for (int d = 0; d < 3; ++d)
    result.true_mm[d] = (tools[0].markers[kPairs[d][0]] - tools[0].markers[kPairs[d][1]]).norm();
  result.arms.resize(arms.size());
  for (std::size_t a = 0; a < arms.size(); ++a) {
    result.arms[a].key = arms[a].key();
    result.arms[a].label = arms[a].label();
  }
  for (int i = 0; i < pose_count; ++i) {
    const SimulatedFrame frame = simulator.Render(i);
    const double distance = (poses[0][i] * MarkerCentroid(tools[0]) - RigCentre(setup.true_rig)).norm();
    for (std::size_t a = 0; a < arms.size(); ++a) {
      const TrackedFrame tracked = arms[a].Track(frame.frame);
      const ToolPose& pose = tracked.tools[0];
      DynamicSample sample;
      sample.distance_mm = distance;
      if (pose.visible) {
        ++result.arms[a].poses_tracked;
        for (int d = 0; d < 3; ++d) {
          const auto& p = pose.markers[kPairs[d][0]];
          const auto& q = pose.markers[kPairs[d][1]];
          if (p && q) sample.error_mm[d] = (*p - *q).norm() - result.true_mm[d];
        }
      }
      result.arms[a].samples.push_back(sample);
    }
    if (setup.progress && (i + 1) % 25 == 0)
      setup.progress("dynamic accuracy: pose " + std::to_string(i + 1) + "/" + std::to_string(pose_count));
  }
  for (auto& arm : result.arms) {
    for (int d = 0; d < 3; ++d) {
      std::vector<double> errors;
      for (const auto& s : arm.samples)
        if (s.error_mm[d]) errors.push_back(*s.error_mm[d]);
      arm.per_distance[d] = ComputeErrorStatistics(errors);
    }
  }
  return result;
}

nlohmann::json ToJson(const DynamicResult& r) {
  static const char* names[3] = {"D16", "D14", "D24"};
  nlohmann::json arms = nlohmann::json::object();
  for (const auto& arm : r.arms) {
    nlohmann::json per = nlohmann::json::object();
    nlohmann::json samples = nlohmann::json::array();
    for (int d = 0; d < 3; ++d) per[names[d]] = ToJson(arm.per_distance[d]);
    for (const auto& s : arm.samples) {
      nlohmann::json e = nlohmann::json::array();
      for (int d = 0; d < 3; ++d) e.push_back(s.error_mm[d] ? nlohmann::json(*s.error_mm[d]) : nlohmann::json());
      samples.push_back({{"distance_mm", s.distance_mm}, {"errors_mm", e}});
    }
    arms[arm.key] = {{"label", arm.label}, {"distances", per}, {"poses_tracked", arm.poses_tracked},
                     {"samples", samples}};
  }
  return {{"poses", r.poses},
          {"true_mm", {{"D16", r.true_mm[0]}, {"D14", r.true_mm[1]}, {"D24", r.true_mm[2]}}},
          {"paper",
           {{"rmse_mm", {{"D16", 0.618}, {"D14", 0.521}, {"D24", 0.577}}},
            {"mae_mm", {{"D16", 0.525}, {"D14", 0.410}, {"D24", 0.462}}},
            {"max_column_mm", {{"D16", 0.407}, {"D14", 0.172}, {"D24", 1.065}}}}},
          {"arms", arms}};
}

}  // namespace nir
