// Synthetic detections through the pinhole + Brown-Conrady model of Geometry/camera_model.h. The
// image radius of a sphere (for merging) is f * r / z, its apparent size under perspective.
#include "Testing/synthetic_detections.h"

#include <algorithm>
#include <cmath>
#include "Testing/random_draws.h"

namespace nir {
namespace {

struct Projected {
  Eigen::Vector2d pixel;
  double radius_px;
  DetectionOwner owner;
};

Eigen::Vector3d ToolFacing(const ToolDefinition& tool) {
  return tool.facing ? tool.facing->normalized() : Eigen::Vector3d::UnitZ();
}

}  // namespace

SyntheticFrame MakeSyntheticFrame(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                                  const SyntheticScene& scene, const SyntheticOptions& options,
                                  std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, options.noise_px);
  const double min_cos = std::cos(options.max_view_angle_deg * M_PI / 180.0);
  const Eigen::Vector3d right_centre = rig.left_from_right().translation();
  std::vector<Projected> in_view[2];
  auto project = [&](int view, const Eigen::Vector3d& point_left, double radius_mm,
                     DetectionOwner owner) {
    const CameraModel& camera = view == 0 ? rig.left : rig.right;
    const Eigen::Vector3d point = view == 0 ? point_left : rig.right_from_left * point_left;
    const auto pixel = camera.Project(point, 2.0);
    if (!pixel) return;
    in_view[view].push_back({*pixel, camera.focal_px() * radius_mm / point.z(), owner});
  };
  for (std::size_t t = 0; t < tools.size() && t < scene.tracker_from_tool.size(); ++t) {
    if (!scene.tracker_from_tool[t]) continue;
    const Eigen::Isometry3d& tracker_from_tool = *scene.tracker_from_tool[t];
    const Eigen::Vector3d facing = tracker_from_tool.linear() * ToolFacing(tools[t]);
    for (std::size_t m = 0; m < tools[t].markers.size(); ++m) {
      if (std::find(scene.hidden.begin(), scene.hidden.end(),
                    std::make_pair(static_cast<int>(t), static_cast<int>(m))) != scene.hidden.end())
        continue;
      const Eigen::Vector3d p = tracker_from_tool * tools[t].markers[m];
      for (int view = 0; view < 2; ++view) {
        const Eigen::Vector3d camera = view == 0 ? Eigen::Vector3d::Zero() : right_centre;
        if (facing.dot((camera - p).normalized()) < min_cos) continue;
        project(view, p, 0.5 * tools[t].marker_diameter_mm,
                {static_cast<int>(t), static_cast<int>(m)});
      }
    }
  }
  for (const Eigen::Vector3d& sphere : scene.loose_spheres)
    for (int view = 0; view < 2; ++view) project(view, sphere, 5.75, {-1, -1});

  SyntheticFrame frame;
  frame.markers_seen_in_both.assign(tools.size(), 0);
  frame.truth_tracker_from_tool = scene.tracker_from_tool;
  std::vector<std::vector<bool>> seen[2];
  for (int view = 0; view < 2; ++view) {
    seen[view].resize(tools.size());
    for (std::size_t t = 0; t < tools.size(); ++t) seen[view][t].assign(tools[t].markers.size(), false);
    const CameraModel& camera = view == 0 ? rig.left : rig.right;
    std::vector<Projected>& list = in_view[view];
    // Overlapping sphere images merge into one blob that a detector rejects: drop both, and report
    // their region as rejected.
    std::vector<bool> merged(list.size(), false);
    for (std::size_t i = 0; i < list.size(); ++i)
      for (std::size_t j = i + 1; j < list.size(); ++j) {
        const double limit = options.merge_distance_px > 0.0 ? options.merge_distance_px
                                                             : list[i].radius_px + list[j].radius_px;
        if ((list[i].pixel - list[j].pixel).norm() < limit) merged[i] = merged[j] = true;
      }
    std::vector<Projected> kept;
    ViewDetections& detections = view == 0 ? frame.left : frame.right;
    for (std::size_t i = 0; i < list.size(); ++i) {
      if (!merged[i]) {
        kept.push_back(list[i]);
        continue;
      }
      // What a blob detector reports for it: a rejected region covering the sphere's image.
      RejectedRegion region;
      const double r = list[i].radius_px;
      region.bounding_box = cv::Rect(static_cast<int>(std::floor(list[i].pixel.x() - r)),
                                     static_cast<int>(std::floor(list[i].pixel.y() - r)),
                                     static_cast<int>(std::ceil(2.0 * r)) + 1,
                                     static_cast<int>(std::ceil(2.0 * r)) + 1);
      region.pixel = list[i].pixel;
      region.reason = RejectReason::kMerged;
      detections.rejected.push_back(region);
    }
    std::uniform_real_distribution<double> u(0.0, camera.width() - 1.0), v(0.0, camera.height() - 1.0);
    for (int g = 0; g < options.glints_per_view; ++g)
      kept.push_back({Eigen::Vector2d(u(rng), v(rng)), 2.0, {-2, -1}});
    if (options.shuffle) std::shuffle(kept.begin(), kept.end(), rng);
    std::vector<DetectionOwner>& owners = view == 0 ? frame.left_owner : frame.right_owner;
    for (const Projected& p : kept) {
      MarkerObservation observation;
      observation.pixel = p.pixel + testing::DrawVector2(noise, rng);
      const auto normalized = camera.PixelToNormalized(observation.pixel);
      if (!normalized) continue;
      observation.normalized = *normalized;
      observation.area_px = M_PI * p.radius_px * p.radius_px;
      observation.circularity = 1.0;
      observation.sigma_px = options.noise_px;
      detections.markers.push_back(observation);
      owners.push_back(p.owner);
      if (p.owner.tool >= 0) seen[view][p.owner.tool][p.owner.marker] = true;
    }
  }
  for (std::size_t t = 0; t < tools.size(); ++t)
    for (std::size_t m = 0; m < tools[t].markers.size(); ++m)
      if (seen[0][t][m] && seen[1][t][m]) ++frame.markers_seen_in_both[t];
  return frame;
}

bool ToolInBothImages(const StereoRig& rig, const ToolDefinition& tool,
                      const Eigen::Isometry3d& tracker_from_tool, double margin_px) {
  for (const Eigen::Vector3d& marker : tool.markers) {
    const Eigen::Vector3d p = tracker_from_tool * marker;
    if (!rig.left.Project(p, margin_px) || !rig.right.Project(rig.right_from_left * p, margin_px))
      return false;
  }
  return true;
}

Eigen::Isometry3d RandomFacingPose(const StereoRig& rig, const ToolDefinition& tool, double min_depth_mm,
                                   double max_depth_mm, double max_angle_deg, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Eigen::Vector3d rig_centre = 0.5 * rig.left_from_right().translation();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& m : tool.markers) centroid += m;
  centroid /= static_cast<double>(tool.markers.size());
  const Eigen::Vector3d facing_tool = ToolFacing(tool);
  Eigen::Isometry3d tracker_from_tool = Eigen::Isometry3d::Identity();
  for (int attempt = 0; attempt < 1000; ++attempt) {
    const double z = min_depth_mm + unit(rng) * (max_depth_mm - min_depth_mm);
    // A point of the left image's central region, pushed to depth z; the image test below decides.
    const Eigen::Vector2d draw = testing::DrawVector2(unit, rng);
    const Eigen::Vector2d pixel(draw.x() * rig.left.width(), draw.y() * rig.left.height());
    const auto normalized = rig.left.PixelToNormalized(pixel);
    if (!normalized) continue;
    const Eigen::Vector3d position = z * normalized->homogeneous();
    // Facing direction: within max_angle of the direction to the rig, uniform on the spherical cap.
    const Eigen::Vector3d to_rig = (rig_centre - position).normalized();
    const double cos_max = std::cos(max_angle_deg * M_PI / 180.0);
    const double cos_angle = 1.0 - unit(rng) * (1.0 - cos_max);
    const double azimuth = 2.0 * M_PI * unit(rng);
    const Eigen::Vector3d any = std::abs(to_rig.x()) < 0.9 ? Eigen::Vector3d::UnitX()
                                                           : Eigen::Vector3d::UnitY();
    const Eigen::Vector3d e1 = to_rig.cross(any).normalized(), e2 = to_rig.cross(e1);
    const double sin_angle = std::sqrt(1.0 - cos_angle * cos_angle);
    const Eigen::Vector3d facing =
        cos_angle * to_rig + sin_angle * (std::cos(azimuth) * e1 + std::sin(azimuth) * e2);
    const Eigen::Matrix3d align =
        Eigen::Quaterniond::FromTwoVectors(facing_tool, facing).toRotationMatrix();
    const Eigen::Matrix3d spin(Eigen::AngleAxisd(2.0 * M_PI * unit(rng), facing));
    tracker_from_tool.linear() = spin * align;
    tracker_from_tool.translation() = position - tracker_from_tool.linear() * centroid;
    if (ToolInBothImages(rig, tool, tracker_from_tool, 20.0)) return tracker_from_tool;
  }
  return tracker_from_tool;
}

}  // namespace nir
