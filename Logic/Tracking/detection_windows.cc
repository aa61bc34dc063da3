// Detection windows of tracking mode (detection_windows.h). A ball of radius R around a camera-frame
// point c bounds x / z between (c_x - R) / (c_z -/+ R) and (c_x + R) / (c_z -/+ R) (the nearer depth
// where the numerator is negative, resp. positive), likewise y / z: a box in undistorted normalized
// coordinates, mapped to pixels through the lens along its border (Hartley & Zisserman 2004, 6.1 for
// the pinhole; the lens map is one-to-one inside its fold radius, CameraModel::InLensDomain).
#include "Tracking/detection_windows.h"

#include <algorithm>
#include <cmath>

namespace nir {
namespace {

// Normalized-coordinate box [lo, hi] of a ball around a camera-frame point; false if it reaches nearer
// than min_depth.
bool BallBox(const Eigen::Vector3d& c, double radius, double min_depth, Eigen::Vector2d* lo, Eigen::Vector2d* hi) {
  if (c.z() - radius < min_depth) return false;
  const double near_z = c.z() - radius, far_z = c.z() + radius;
  for (int i = 0; i < 2; ++i) {
    const double low = c[i] - radius, high = c[i] + radius;
    (*lo)[i] = low / (low < 0.0 ? near_z : far_z);
    (*hi)[i] = high / (high > 0.0 ? near_z : far_z);
  }
  return true;
}

// Pixel box of a normalized box: its border sampled through the lens, grown by margin, clipped. The
// lens map is one-to-one inside its fold radius, so the image of the box is bounded by the image of its
// border (sampled: the margin holds the border's bulge between samples).
std::optional<cv::Rect> PixelBox(const CameraModel& camera, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                                 double margin_px) {
  // Corners and edge midpoints, each once.
  constexpr double kBorder[8][2] = {{0, 0}, {0.5, 0}, {1, 0}, {1, 0.5}, {1, 1}, {0.5, 1}, {0, 1}, {0, 0.5}};
  double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
  for (const auto& [u, v] : kBorder) {
    Eigen::Vector2d n(lo.x() + u * (hi.x() - lo.x()), lo.y() + v * (hi.y() - lo.y()));
    // Beyond the lens's fold radius nothing is detected (kNotInLensDomain): the border there is the
    // fold circle's.
    if (!camera.InLensDomain(n)) n *= 0.999 * camera.fold_radius() / n.norm();
    if (!camera.InLensDomain(n)) return std::nullopt;
    const Eigen::Vector2d p = camera.NormalizedToPixel(n);
    x0 = std::min(x0, p.x()), y0 = std::min(y0, p.y()), x1 = std::max(x1, p.x()), y1 = std::max(y1, p.y());
  }
  const int left = static_cast<int>(std::floor(x0 - margin_px)), top = static_cast<int>(std::floor(y0 - margin_px));
  const int right = static_cast<int>(std::ceil(x1 + margin_px)), bottom = static_cast<int>(std::ceil(y1 + margin_px));
  return cv::Rect(left, top, right - left + 1, bottom - top + 1) & cv::Rect(0, 0, camera.width(), camera.height());
}

}  // namespace

std::optional<DetectionWindows> PredictedDetectionWindows(const StereoRig& rig,
                                                          const std::vector<std::vector<Eigen::Vector3d>>& evidence_points,
                                                          const std::vector<PredictedTool>& predicted,
                                                          const DetectionWindowOptions& options) {
  DetectionWindows windows;
  double area = 0.0;
  for (const PredictedTool& p : predicted) {
    if (p.tool < 0 || p.tool >= static_cast<int>(evidence_points.size())) return std::nullopt;
    const double radius = p.window_mm + options.evidence_margin_mm + options.sphere_radius_mm;
    for (int view = 0; view < 2; ++view) {
      const CameraModel& camera = view == 0 ? rig.left : rig.right;
      const Eigen::Isometry3d camera_from_tool =
          (view == 0 ? Eigen::Isometry3d::Identity() : rig.right_from_left) * p.tracker_from_tool;
      for (const Eigen::Vector3d& point : evidence_points[p.tool]) {
        Eigen::Vector2d lo, hi;
        if (!BallBox(camera_from_tool * point, radius, options.min_depth_mm, &lo, &hi)) return std::nullopt;
        const std::optional<cv::Rect> box = PixelBox(camera, lo, hi, options.margin_px);
        if (!box) return std::nullopt;
        if (box->area() <= 0) continue;
        (view == 0 ? windows.left : windows.right).push_back(*box);
        area += box->area() / static_cast<double>(camera.width() * camera.height());
      }
    }
  }
  windows.area_fraction = 0.5 * area;
  return windows;
}

}  // namespace nir
