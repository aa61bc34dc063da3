// A scene motion that replays a list of poses, one per frame: the experiments sample their poses up front
// (so that every pipeline sees the same frames and the truth is known exactly) and hand them to the
// simulator through this motion.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "Simulation/scene_motion.h"

namespace nir {

class PoseSequenceMotion : public SceneMotion {
 public:
  explicit PoseSequenceMotion(std::vector<Eigen::Isometry3d> tracker_from_object);
  // Pose of frame `index`; throws std::out_of_range beyond the list.
  Eigen::Isometry3d PoseAt(std::int64_t index, double time_s, std::uint64_t seed) const override;
  std::size_t size() const { return poses_.size(); }

 private:
  std::vector<Eigen::Isometry3d> poses_;
};

// A pose far behind both cameras: an object "absent" from a frame (rendered nowhere, never visible).
Eigen::Isometry3d AbsentPose();

}  // namespace nir
