// Experiment 3, static accuracy (paper sec. 3.4, Table 5: a coordinate-measuring machine moves the tool
// 5, 10, 15, 20 mm along one axis at six positions: 1.2, 1.4 and 2.0 m on the optical axis, 1.6 and 1.8 m
// off it horizontally, 1.6 m off it vertically; RMSE of the moved distance 0.62 / 0.93 / 1.22 / 1.18 mm).
// Here the "CMM" is exact: each trial places the tool at the position (facing the rig within 20 degrees,
// fresh orientation per trial), then translates it by 5, 10, 15, 20 mm along the tracker X axis; one
// frame per stop. The measured move is |tip(s) - tip(0)|; its error is measured - s.
#include <cmath>

#include <nlohmann/json.hpp>

#include "Evaluation/experiments.h"
#include "Evaluation/pose_sampling.h"
#include "Simulation/stereo_simulator.h"

namespace nir {

std::vector<StaticPositionSpec> PaperStaticPositions() {
  // The paper gives distances and "off-axis" without the offsets; these keep the whole tool (and
  // its 5-20 mm moves) inside both images.
  return {{"1.2 m on axis", 1200.0, 0.0, 0.0},     {"1.4 m on axis", 1400.0, 0.0, 0.0},
          {"2.0 m on axis", 2000.0, 0.0, 0.0},     {"1.6 m, 250 mm right", 1600.0, 250.0, 0.0},
          {"1.8 m, 300 mm right", 1800.0, 300.0, 0.0}, {"1.6 m, 150 mm up", 1600.0, 0.0, -150.0}};
}

StaticResult RunStaticAccuracyExperiment(const ExperimentSetup& setup, int trials_per_position,
                                         std::vector<StaticPositionSpec> positions) {
  const std::vector<double> steps = {0.0, 5.0, 10.0, 15.0, 20.0};
  const std::vector<ToolDefinition> tools = {PaperTool('A')};
  PlacementLimits limits;
  limits.max_facing_angle_deg = 20.0;
  limits.max_roll_deg = 20.0;
  limits.margin_px = 10.0;
  std::uint64_t rng = MixSeed(setup.seed, 301);
  const Eigen::Vector3d axis = RigViewingAxis(setup.true_rig);
  const Eigen::Vector3d centre = RigCentre(setup.true_rig);
  std::vector<std::vector<Eigen::Isometry3d>> poses(1);
  for (const auto& spec : positions) {
    const Eigen::Vector3d centroid = centre + spec.distance_mm * axis +
                                     Eigen::Vector3d(spec.right_mm, spec.down_mm, 0.0);
    for (int trial = 0; trial < trials_per_position; ++trial) {
      Eigen::Isometry3d base;
      int attempt = 0;
      for (; attempt < 1000; ++attempt) {
        base = FacingPoseAt(setup.true_rig, tools[0], centroid, limits, rng);
        Eigen::Isometry3d last = base;
        last.translation().x() += steps.back();
        if (ToolAndTipInBothImages(setup.true_rig, tools[0], base, limits.margin_px) &&
            ToolAndTipInBothImages(setup.true_rig, tools[0], last, limits.margin_px))
          break;
      }
      if (attempt == 1000)
        throw std::runtime_error("static accuracy: the rig cannot see the tool at " + spec.name);
      for (double s : steps) {
        Eigen::Isometry3d tracker_from_tool = base;
        tracker_from_tool.translation().x() += s;
        poses[0].push_back(tracker_from_tool);
      }
    }
  }
  StereoSimulator simulator(MakeReplayScene(setup, tools, poses, {}, MixSeed(setup.seed, 302)));
  std::vector<EvaluationArm> arms =
      MakeArms({"default", "paper"}, setup.true_rig, setup.calibrated_rig, tools);
  const std::size_t moves = steps.size() - 1;
  // errors[arm][position][step]
  std::vector<std::vector<std::vector<std::vector<double>>>> errors(
      arms.size(), std::vector<std::vector<std::vector<double>>>(
                       positions.size(), std::vector<std::vector<double>>(moves)));
  std::vector<int> missing(arms.size(), 0);
  std::int64_t index = 0;
  for (std::size_t p = 0; p < positions.size(); ++p) {
    for (int trial = 0; trial < trials_per_position; ++trial) {
      std::vector<std::vector<std::optional<Eigen::Vector3d>>> tips(arms.size());
      for (std::size_t s = 0; s < steps.size(); ++s, ++index) {
        const SimulatedFrame frame = simulator.Render(index);
        for (std::size_t a = 0; a < arms.size(); ++a) {
          const TrackedFrame tracked = arms[a].Track(frame.frame);
          const ToolPose& pose = tracked.tools[0];
          tips[a].push_back(pose.visible ? pose.tip : std::nullopt);
        }
      }
      for (std::size_t a = 0; a < arms.size(); ++a) {
        for (std::size_t s = 1; s < steps.size(); ++s) {
          if (!tips[a][0] || !tips[a][s]) {
            ++missing[a];
            continue;
          }
          errors[a][p][s - 1].push_back((*tips[a][s] - *tips[a][0]).norm() - steps[s]);
        }
      }
    }
    if (setup.progress)
      setup.progress("static accuracy: " + positions[p].name + " (" + std::to_string(p + 1) + "/" +
                     std::to_string(positions.size()) + ")");
  }
  StaticResult result;
  result.positions = positions;
  result.trials_per_position = trials_per_position;
  for (std::size_t a = 0; a < arms.size(); ++a) {
    StaticArm arm;
    arm.key = arms[a].key();
    arm.label = arms[a].label();
    arm.steps_mm.assign(steps.begin() + 1, steps.end());
    arm.moves_missing = missing[a];
    std::vector<double> all;
    std::vector<std::vector<double>> by_step(moves);
    for (std::size_t p = 0; p < positions.size(); ++p) {
      std::vector<double> pooled;
      std::vector<ErrorStatistics> row;
      for (std::size_t s = 0; s < moves; ++s) {
        const auto& e = errors[a][p][s];
        row.push_back(ComputeErrorStatistics(e));
        pooled.insert(pooled.end(), e.begin(), e.end());
        by_step[s].insert(by_step[s].end(), e.begin(), e.end());
      }
      arm.per_position_step.push_back(row);
      arm.per_position.push_back(ComputeErrorStatistics(pooled));
      all.insert(all.end(), pooled.begin(), pooled.end());
    }
    for (const auto& e : by_step) arm.per_step.push_back(ComputeErrorStatistics(e));
    arm.overall = ComputeErrorStatistics(all);
    result.arms.push_back(std::move(arm));
  }
  return result;
}

nlohmann::json ToJson(const StaticResult& r) {
  nlohmann::json positions = nlohmann::json::array();
  for (const auto& p : r.positions)
    positions.push_back({{"name", p.name}, {"distance_mm", p.distance_mm}, {"right_mm", p.right_mm},
                         {"down_mm", p.down_mm}});
  nlohmann::json arms = nlohmann::json::object();
  for (const auto& arm : r.arms) {
    nlohmann::json per_step = nlohmann::json::object();
    for (std::size_t s = 0; s < arm.steps_mm.size(); ++s)
      per_step[std::to_string(static_cast<int>(arm.steps_mm[s])) + "mm"] = ToJson(arm.per_step[s]);
    nlohmann::json per_position = nlohmann::json::array();
    for (std::size_t p = 0; p < arm.per_position.size(); ++p) {
      nlohmann::json steps = nlohmann::json::object();
      for (std::size_t s = 0; s < arm.steps_mm.size(); ++s)
        steps[std::to_string(static_cast<int>(arm.steps_mm[s])) + "mm"] = ToJson(arm.per_position_step[p][s]);
      per_position.push_back({{"position", r.positions[p].name},
                              {"all_steps", ToJson(arm.per_position[p])},
                              {"steps", steps}});
    }
    arms[arm.key] = {{"label", arm.label},
                     {"per_step", per_step},
                     {"per_position", per_position},
                     {"overall", ToJson(arm.overall)},
                     {"moves_missing", arm.moves_missing}};
  }
  return {{"positions", positions},
          {"trials_per_position", r.trials_per_position},
          {"paper_rmse_mm", {{"5mm", 0.62}, {"10mm", 0.93}, {"15mm", 1.22}, {"20mm", 1.18}}},
          {"arms", arms}};
}

}  // namespace nir
