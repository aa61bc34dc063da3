// Stereo rendering of a scene and its ground truth (see stereo_simulator.h).
#include "Simulation/stereo_simulator.h"

#include <cstdio>

namespace nir {

StereoSimulator::StereoSimulator(Scene scene)
    : scene_(std::move(scene)),
      left_(scene_.rig.left, scene_.sensor, scene_.render),
      right_(scene_.rig.right, scene_.sensor, scene_.render) {}

std::string StereoSimulator::FrameName(std::int64_t index) {
  char name[32];
  std::snprintf(name, sizeof name, "%06lld", static_cast<long long>(index));
  return name;
}

TrackedFrame TruthFromVisibility(const Scene& scene, const SceneState& state,
                                 const std::vector<SphereViewTruth>& left,
                                 const std::vector<SphereViewTruth>& right) {
  TrackedFrame truth;
  truth.tools.resize(scene.tools.size());
  for (std::size_t t = 0; t < scene.tools.size(); ++t) {
    truth.tools[t].name = scene.tools[t].definition.name;
    truth.tools[t].markers.assign(scene.tools[t].definition.markers.size(), std::nullopt);
  }
  std::vector<int> seen(scene.tools.size(), 0);
  for (std::size_t s = 0; s < state.spheres.size(); ++s) {
    if (!left[s].visible || !right[s].visible) continue;
    const int tool = state.sphere_tool[s];
    if (tool < 0) {
      truth.stray_markers.push_back(state.spheres[s].centre);
    } else {
      truth.tools[tool].markers[state.sphere_marker[s]] = state.spheres[s].centre;
      ++seen[tool];
    }
  }
  for (std::size_t t = 0; t < scene.tools.size(); ++t) {
    ToolPose& pose = truth.tools[t];
    const ToolDefinition& definition = scene.tools[t].definition;
    pose.visible = seen[t] >= definition.min_visible_markers;
    if (!pose.visible) continue;
    pose.tracker_from_tool = state.tracker_from_tool[t];
    if (definition.tip) pose.tip = state.tracker_from_tool[t] * *definition.tip;
    pose.fre_mm = 0.0;
  }
  return truth;
}

SimulatedFrame StereoSimulator::Render(std::int64_t index) {
  SimulatedFrame result;
  result.state = SceneStateAt(scene_, index);
  const std::uint64_t frame_seed = MixSeed(scene_.seed, static_cast<std::uint64_t>(index));
  ViewRender left = left_.Render(Eigen::Isometry3d::Identity(), result.state.spheres, result.state.glints,
                                 MixSeed(frame_seed, 1));
  result.right_from_left = TrueRightFromLeft(scene_, index);
  ViewRender right = right_.Render(result.right_from_left, result.state.spheres, result.state.glints,
                                   MixSeed(frame_seed, 2));
  result.frame.name = FrameName(index);
  result.frame.index = index;
  result.frame.timestamp_left = result.frame.timestamp_right = static_cast<double>(index) / scene_.frame_rate_hz;
  result.frame.left = std::move(left.image);
  result.frame.right = std::move(right.image);
  result.left = std::move(left.spheres);
  result.right = std::move(right.spheres);
  result.truth = TruthFromVisibility(scene_, result.state, result.left, result.right);
  result.truth.frame = result.frame.name;
  result.truth.timestamp = result.frame.timestamp();
  return result;
}

}  // namespace nir
