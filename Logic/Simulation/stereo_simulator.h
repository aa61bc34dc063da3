// Renders a scene through both cameras of its rig, frame by frame, with the ground truth in the shape of
// the tracking output (docs/interfaces.md): every tool on every frame; a marker's position where it is
// visible in both views (null elsewhere); a tool visible when at least min_visible_markers of its
// markers are; tip from the tool definition; loose spheres visible in both views as stray markers.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "Geometry/tool_pose.h"
#include "Sequence/stereo_frame.h"
#include "Simulation/scene.h"
#include "Simulation/sphere_renderer.h"

namespace nir {

struct SimulatedFrame {
  StereoFrame frame;                        // name "000007", timestamps index / frame rate
  TrackedFrame truth;
  SceneState state;                         // everything rendered, tracker frame
  std::vector<SphereViewTruth> left, right; // per sphere of state.spheres
  Eigen::Isometry3d right_from_left = Eigen::Isometry3d::Identity();  // the right camera as rendered
};

// Not thread-safe (renderers cache lens rays): one per thread. Frames can be rendered in any order;
// the same scene and index always give the same images.
class StereoSimulator {
 public:
  explicit StereoSimulator(Scene scene);
  SimulatedFrame Render(std::int64_t index);
  const Scene& scene() const { return scene_; }
  static std::string FrameName(std::int64_t index);

 private:
  Scene scene_;
  SphereRenderer left_, right_;
};

// Truth of one frame from its scene state and per-view visibility (exposed for tests and tools).
TrackedFrame TruthFromVisibility(const Scene& scene, const SceneState& state,
                                 const std::vector<SphereViewTruth>& left,
                                 const std::vector<SphereViewTruth>& right);

}  // namespace nir
