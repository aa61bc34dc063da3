// Negative evidence for the default recognizer (default_recognizer_impl.h): hypothesis verification by
// the features a model predicts but the image lacks (Grimson, "Object Recognition by Computer", MIT
// Press 1990, ch. 10), and markers a hypothesis predicts where only one view shows them.
#include "Recognition/default_recognizer_impl.h"

#include <algorithm>
#include <cmath>

namespace nir {

using namespace default_recognition;

// True when `view` has a reason not to show a sphere at point_left (tracker frame): its image would
// touch the border or leave the lens's one-to-one region, or it falls on a detection (hidden behind,
// or merged with, another sphere) or on a region the detector rejected (merged blob, glint, ...).
bool DefaultRecognizer::Impl::AbsenceExplained(int view, const Eigen::Vector3d& point_left, double radius_mm) const {
  const CameraModel& camera = view == 0 ? rig.left : rig.right;
  const ViewDetections& detections = view == 0 ? *frame_left : *frame_right;
  const Eigen::Vector3d point = view == 0 ? point_left : rig.right_from_left * point_left;
  if (point.z() <= 0.0) return true;
  const double radius_px = camera.focal_px() * radius_mm / point.z();
  const auto pixel = camera.Project(point, radius_px + 2.0);
  if (!pixel) return true;
  const double near_px = std::max(radius_px, 2.0) + 1.0;
  for (const MarkerObservation& m : detections.markers)
    if ((m.pixel - *pixel).squaredNorm() < near_px * near_px) return true;
  const double grow = radius_px + 1.0;
  for (const RejectedRegion& r : detections.rejected) {
    const cv::Rect& box = r.bounding_box;
    if (pixel->x() >= box.x - grow && pixel->x() <= box.x + box.width - 1 + grow &&
        pixel->y() >= box.y - grow && pixel->y() <= box.y + box.height - 1 + grow)
      return true;
  }
  return false;
}

// The detection of `view` nearest to where point_left (tracker frame) projects, within the epipolar
// tolerance; -1 when none (or the point does not project into the view).
int DefaultRecognizer::Impl::DetectionAt(int view, const Eigen::Vector3d& point_left) const {
  const CameraModel& camera = view == 0 ? rig.left : rig.right;
  const Eigen::Vector3d p = view == 0 ? point_left : rig.right_from_left * point_left;
  if (p.z() <= 0.0) return -1;
  const auto pixel = camera.Project(p, 0.0);
  if (!pixel) return -1;
  const auto& markers = (view == 0 ? frame_left : frame_right)->markers;
  int nearest = -1;
  double nearest_sq = monocular_tolerance_px * monocular_tolerance_px;
  for (int d = 0; d < static_cast<int>(markers.size()); ++d) {
    const double d_sq = (markers[d].pixel - *pixel).squaredNorm();
    if (d_sq < nearest_sq) {
      nearest_sq = d_sq;
      nearest = d;
    }
  }
  return nearest;
}

// Unassigned markers of the hypothesis that one view shows where it predicts them (a detection within
// the epipolar tolerance that no hypothesis of another tool uses as a marker seen by both cameras)
// while the other view has nothing there and explains why (AbsenceExplained): one sphere hidden
// behind another, or merged with a glint, in that view. Also, without a ray, those both views show at the prediction
// but that did not pair into an assigned candidate (one centre pulled off by a touching glint).
// Breaks ties in the interpretation, where tools that differ in a marker seen by one camera alone,
// or seen off centre (the paper's B without A3 and C without A3), would otherwise tie.
std::vector<MonocularMarker> DefaultRecognizer::Impl::MonocularMarkers(const ToolModel& model, const Hypothesis& h) const {
  std::vector<MonocularMarker> found;
  const double radius_mm = 0.5 * model.definition->marker_diameter_mm;
  for (int m = 0; m < model.marker_count; ++m) {
    if (h.assignment[m] >= 0) continue;
    const Eigen::Vector3d p_left = h.tracker_from_tool * model.definition->markers[m];
    const std::array<int, 2> at = {DetectionAt(0, p_left), DetectionAt(1, p_left)};
    if (at[0] >= 0 && at[1] >= 0) {
      if (!ClaimedByAnother(0, at[0], h) && !ClaimedByAnother(1, at[1], h)) found.push_back({m, -1, -1});
      continue;
    }
    for (int view = 0; view < 2; ++view) {
      if (at[view] >= 0 && !ClaimedByAnother(view, at[view], h) && at[1 - view] < 0 &&
          AbsenceExplained(1 - view, p_left, radius_mm)) {
        found.push_back({m, view, at[view]});
        break;
      }
    }
  }
  return found;
}

// The line of sight of a detection, tracker frame.
ViewRay DefaultRecognizer::Impl::ViewRayOf(int view, int detection) const {
  const MarkerObservation& m = (view == 0 ? frame_left : frame_right)->markers[detection];
  const CameraModel& camera = view == 0 ? rig.left : rig.right;
  ViewRay ray;
  const Eigen::Vector3d direction_camera = m.normalized.homogeneous().normalized();
  if (view == 0) {
    ray.direction = direction_camera;
  } else {
    ray.origin = right_centre;
    ray.direction = left_from_right_rotation * direction_camera;
  }
  const double sigma_px = m.sigma_px > 0.0 ? m.sigma_px : options.default_sigma_px;
  ray.sigma_rad = sigma_px / camera.focal_px();
  return ray;
}

// Markers of the hypothesis left unmatched although both cameras should show them in plain sight.
// The hypothesis already faces both cameras, so its markers' fronts are turned to them.
int DefaultRecognizer::Impl::RefutedMarkers(const ToolModel& model, const Hypothesis& h) const {
  int refuted = 0;
  const double radius_mm = 0.5 * model.definition->marker_diameter_mm;
  for (int m = 0; m < model.marker_count; ++m) {
    if (h.assignment[m] >= 0) continue;
    const Eigen::Vector3d p = h.tracker_from_tool * model.definition->markers[m];
    if (!AbsenceExplained(0, p, radius_mm) && !AbsenceExplained(1, p, radius_mm)) ++refuted;
  }
  return refuted;
}

}  // namespace nir
