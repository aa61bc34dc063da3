// Tools in constant-velocity motion (moving_frames.h), projected by MakeSyntheticFrame.
#include "Testing/moving_frames.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "Testing/random_draws.h"
#include "Testing/recognition_timing.h"

namespace nir {
namespace {

Eigen::Vector3d MovingUnitVector(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  return testing::DrawVector3(normal, rng).normalized();
}

Eigen::Vector3d MovingCentroid(const ToolDefinition& tool) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& m : tool.markers) centroid += m;
  return centroid / static_cast<double>(tool.markers.size());
}

std::vector<Eigen::Vector3d> MovingLooseSpheres(const StereoRig& rig, const MotionOptions& options, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Eigen::Vector3d> spheres;
  for (int s = 0; s < options.loose_spheres; ++s) {
    const double z = options.min_depth_mm + unit(rng) * (options.max_depth_mm - options.min_depth_mm);
    const Eigen::Vector2d draw = testing::DrawVector2(unit, rng);
    const auto normalized =
        rig.left.PixelToNormalized(Eigen::Vector2d(draw.x() * rig.left.width(), draw.y() * rig.left.height()));
    if (normalized) spheres.push_back(z * normalized->homogeneous());
  }
  return spheres;
}

std::vector<std::optional<Eigen::Isometry3d>> MovingPlacement(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                                                              const MotionOptions& options, std::uint32_t seed) {
  TimingFrameOptions placement;
  placement.frames = 1;
  placement.loose_spheres = 0;
  placement.min_depth_mm = options.min_depth_mm;
  placement.max_depth_mm = options.max_depth_mm;
  placement.max_angle_deg = options.max_angle_deg;
  placement.seed = seed;
  return MakeTimingFrames(rig, tools, placement).front().truth_tracker_from_tool;
}

}  // namespace

Eigen::Isometry3d MovedPose(const Eigen::Isometry3d& start, const Eigen::Vector3d& centre_tool,
                            const Eigen::Vector3d& velocity, const Eigen::Vector3d& turn, double t) {
  Eigen::Isometry3d pose = start;
  const double angle = turn.norm() * t;
  if (angle > 0.0) pose.linear() = Eigen::AngleAxisd(angle, turn.normalized()).toRotationMatrix() * start.linear();
  const Eigen::Vector3d centre = start * centre_tool + velocity * t;
  pose.translation() = centre - pose.linear() * centre_tool;
  return pose;
}

std::vector<SyntheticFrame> MakeMovingFrames(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                                             const MotionOptions& options) {
  std::mt19937 rng(options.seed);
  SyntheticOptions synthetic;
  synthetic.noise_px = options.noise_px;
  synthetic.glints_per_view = options.glints_per_view;
  std::vector<SyntheticFrame> frames;
  std::vector<std::optional<Eigen::Isometry3d>> start;
  std::vector<Eigen::Vector3d> velocity(tools.size()), turn(tools.size());
  SyntheticScene scene;
  for (int f = 0; f < options.frames; ++f) {
    const int step = f % std::max(1, options.frames_per_placement);
    if (step == 0) {
      start = MovingPlacement(rig, tools, options, static_cast<std::uint32_t>(rng()));
      if (options.tools_per_placement > 0) {
        std::vector<int> order(tools.size());
        for (std::size_t t = 0; t < order.size(); ++t) order[t] = static_cast<int>(t);
        std::shuffle(order.begin(), order.end(), rng);
        for (std::size_t k = options.tools_per_placement; k < order.size(); ++k) start[order[k]].reset();
      }
      for (std::size_t t = 0; t < tools.size(); ++t) {
        velocity[t] = options.speed_mm_per_s * MovingUnitVector(rng);
        turn[t] = options.turn_deg_per_s * M_PI / 180.0 * MovingUnitVector(rng);
      }
      scene.loose_spheres = MovingLooseSpheres(rig, options, rng);
    }
    scene.tracker_from_tool.assign(tools.size(), std::nullopt);
    for (std::size_t t = 0; t < tools.size(); ++t)
      if (start[t])
        scene.tracker_from_tool[t] = MovedPose(*start[t], MovingCentroid(tools[t]), velocity[t], turn[t], step / options.rate_hz);
    frames.push_back(MakeSyntheticFrame(rig, tools, scene, synthetic, rng));
  }
  return frames;
}

std::vector<SyntheticFrame> MakeCrossingFrames(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                                               int crossing, const MotionOptions& options) {
  std::mt19937 rng(options.seed);
  SyntheticOptions synthetic;
  synthetic.noise_px = options.noise_px;
  synthetic.glints_per_view = options.glints_per_view;
  SyntheticScene scene;
  scene.tracker_from_tool = MovingPlacement(rig, tools, options, options.seed);
  scene.loose_spheres = MovingLooseSpheres(rig, options, rng);
  // Facing the rig, at mid depth, from 300 mm beyond the left image's left edge to as far beyond its right.
  const double depth = 0.5 * (options.min_depth_mm + options.max_depth_mm);
  const double half_width = 0.5 * rig.left.width() / rig.left.focal_px() * depth;
  const Eigen::Vector3d centre_tool = MovingCentroid(tools[crossing]);
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  start.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();  // facing (+z) to the rig
  const Eigen::Vector3d begin(-half_width - 300.0, 0.0, depth);
  start.translation() = begin - start.linear() * centre_tool;
  const Eigen::Vector3d velocity(options.speed_mm_per_s, 0.0, 0.0);
  const int count = static_cast<int>(std::ceil((2.0 * half_width + 600.0) / options.speed_mm_per_s * options.rate_hz));
  std::vector<SyntheticFrame> frames;
  for (int f = 0; f < count; ++f) {
    scene.tracker_from_tool[crossing] = MovedPose(start, centre_tool, velocity, Eigen::Vector3d::Zero(), f / options.rate_hz);
    frames.push_back(MakeSyntheticFrame(rig, tools, scene, synthetic, rng));
  }
  return frames;
}

}  // namespace nir
