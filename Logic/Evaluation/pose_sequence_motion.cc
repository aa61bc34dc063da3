// Replays sampled poses (see pose_sequence_motion.h).
#include "Evaluation/pose_sequence_motion.h"

#include <stdexcept>
#include <string>

namespace nir {

PoseSequenceMotion::PoseSequenceMotion(std::vector<Eigen::Isometry3d> tracker_from_object)
    : poses_(std::move(tracker_from_object)) {}

Eigen::Isometry3d PoseSequenceMotion::PoseAt(std::int64_t index, double, std::uint64_t) const {
  if (index < 0 || static_cast<std::size_t>(index) >= poses_.size())
    throw std::out_of_range("PoseSequenceMotion: frame " + std::to_string(index) + " beyond the " +
                            std::to_string(poses_.size()) + " poses sampled");
  return poses_[static_cast<std::size_t>(index)];
}

Eigen::Isometry3d AbsentPose() {
  Eigen::Isometry3d tracker_from_tool = Eigen::Isometry3d::Identity();
  tracker_from_tool.translation() = Eigen::Vector3d(0.0, 0.0, -10000.0);
  return tracker_from_tool;
}

}  // namespace nir
