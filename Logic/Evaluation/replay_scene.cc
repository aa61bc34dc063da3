// Scenes replaying sampled poses (experiments.h: MakeReplayScene).
#include <memory>

#include "Evaluation/experiments.h"
#include "Evaluation/pose_sequence_motion.h"

namespace nir {

Scene MakeReplayScene(const ExperimentSetup& setup, const std::vector<ToolDefinition>& tools,
                      const std::vector<std::vector<Eigen::Isometry3d>>& tool_poses,
                      const std::vector<std::vector<Eigen::Vector3d>>& loose_positions,
                      std::uint64_t seed) {
  Scene scene;
  scene.source = "nirtrack eval";
  scene.rig = setup.true_rig;
  scene.sensor = setup.sensor;
  scene.render = setup.render;
  scene.seed = seed;
  scene.frames = tool_poses.empty() ? 0 : static_cast<std::int64_t>(tool_poses.front().size());
  for (std::size_t t = 0; t < tools.size(); ++t) {
    SceneTool tool;
    tool.definition = tools[t];
    tool.motion = std::make_shared<PoseSequenceMotion>(tool_poses[t]);
    scene.tools.push_back(std::move(tool));
  }
  for (const auto& positions : loose_positions) {
    std::vector<Eigen::Isometry3d> poses;
    for (const auto& p : positions) {
      Eigen::Isometry3d tracker_from_tool = Eigen::Isometry3d::Identity();
      tracker_from_tool.translation() = p;
      poses.push_back(tracker_from_tool);
    }
    SceneLooseSphere sphere;
    sphere.motion = std::make_shared<PoseSequenceMotion>(std::move(poses));
    scene.loose_spheres.push_back(std::move(sphere));
  }
  return scene;
}

}  // namespace nir
