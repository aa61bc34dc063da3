// Tool pose from matched markers: least-squares rigid fit (Arun, Huang & Blostein 1987, via
// Geometry/rigid_fit.h) with per-marker gating, or the paper's frame of eq. (18)-(21) (Wang, Zhong &
// Zhu 2022, sec. 2.6); tip, FRE and the reference-tool re-expression.
#include "Reconstruction/tool_pose_estimation.h"

#include "Reconstruction/ray_constrained_pose.h"
#include "Reconstruction/target_registration_error.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "Geometry/axis_pose.h"
#include "Geometry/rigid_fit.h"
#include "Geometry/stereo_rig.h"

namespace nir {

const char* ToString(PoseMethod method) {
  return method == PoseMethod::kPaperFrame ? "paper" : "rigid";
}

PoseMethod PoseMethodFromString(const std::string& name) {
  if (name == "rigid") return PoseMethod::kRigidFit;
  if (name == "paper") return PoseMethod::kPaperFrame;
  throw std::invalid_argument("unknown pose method '" + name + "' (expected rigid or paper)");
}

namespace {

int MinVisible(const ToolDefinition& tool) {
  return std::clamp(tool.min_visible_markers, 3, static_cast<int>(tool.markers.size()));
}

// Markers seen by one camera only (a ray, no point).
int RayCount(const ToolMatch& match) {
  int rays = 0;
  for (const MarkerMatch& m : match.markers) rays += m.ray && !m.point;
  return rays;
}

// Fewest triangulated markers the fit may keep: the tool's minimum, of which markers seen by one
// camera may stand in for all but three (they are checked against the fit in RefineWithRays).
int MinPoints(const ToolDefinition& tool, const ToolMatch& match) {
  if (tool.dof == 5) return MinVisible(tool);  // rays are not used for 5-DOF tools
  return std::max(3, MinVisible(tool) - RayCount(match));
}

// Residuals of every used marker under `pose`; fills FRE.
double Rms(const ToolDefinition& tool, const std::vector<std::optional<Eigen::Vector3d>>& points,
           const Eigen::Isometry3d& pose, double* max_residual) {
  double sum = 0.0;
  int count = 0;
  *max_residual = 0.0;
  for (std::size_t m = 0; m < points.size(); ++m) {
    if (!points[m]) continue;
    const double r = (pose * tool.markers[m] - *points[m]).norm();
    sum += r * r;
    *max_residual = std::max(*max_residual, r);
    ++count;
  }
  return count ? std::sqrt(sum / count) : 0.0;
}

// Inverse-variance weight of a matched marker (1 / trace of its covariance), or 0 when unknown.
double MarkerWeight(const ToolMatch& match, std::size_t m) {
  if (m >= match.markers.size()) return 0.0;
  const double variance = match.markers[m].covariance.trace();
  return variance > 0.0 && std::isfinite(variance) ? 1.0 / variance : 0.0;
}

// Weighted by the markers' inverse variances when the recognizer gives every one (a marker split out
// of a merged blob is centred less precisely than a whole one and must not pull the pose as much);
// unweighted otherwise. The FRE stays the plain RMS of the residuals.
bool RigidPose(const ToolDefinition& tool, const ToolMatch& match,
               std::vector<std::optional<Eigen::Vector3d>>& points, const PoseOptions& options,
               ToolPose* pose, std::vector<double>* used_weights) {
  while (true) {
    std::vector<Eigen::Vector3d> source, target;
    std::vector<double> weights;
    std::vector<int> index;
    bool all_weighted = true;
    for (std::size_t m = 0; m < points.size(); ++m)
      if (points[m]) {
        source.push_back(tool.markers[m]);
        target.push_back(*points[m]);
        index.push_back(static_cast<int>(m));
        weights.push_back(MarkerWeight(match, m));
        all_weighted = all_weighted && weights.back() > 0.0;
      }
    if (static_cast<int>(source.size()) < MinPoints(tool, match)) return false;
    if (!all_weighted) weights.clear();
    const std::optional<RigidFitResult> fitted =
        tool.dof == 5 ? TryFitAxisPose(source, target, weights) : TryFitRigid(source, target, weights);
    if (!fitted) return false;
    const RigidFitResult& fit = *fitted;
    const auto worst = std::max_element(fit.residuals.begin(), fit.residuals.end());
    if (*worst > options.max_marker_error_mm) {
      points[index[worst - fit.residuals.begin()]].reset();
      continue;
    }
    pose->tracker_from_tool = fit.target_from_source;
    double sum_sq = 0.0;
    for (double r : fit.residuals) sum_sq += r * r;
    pose->fre_mm = std::sqrt(sum_sq / fit.residuals.size());
    if (used_weights) {
      used_weights->assign(points.size(), 0.0);
      for (std::size_t k = 0; k < index.size(); ++k) (*used_weights)[index[k]] = weights.empty() ? 1.0 : weights[k];
    }
    return true;
  }
}

bool PaperPose(const ToolDefinition& tool, const std::vector<std::optional<Eigen::Vector3d>>& points,
               const PoseOptions& options, ToolPose* pose) {
  if (points.size() < 4 || !points[0] || !points[1] || !points[3]) return false;
  int count = 0;
  for (const auto& p : points) count += p.has_value();
  if (count < MinVisible(tool)) return false;
  // Eq. (18)-(20): R = [n_x, n_y, n_z], T = P_A1.
  const Eigen::Vector3d a1 = *points[0];
  const Eigen::Vector3d n_x = (*points[1] - a1).normalized();
  const Eigen::Vector3d n_y = (*points[3] - a1).normalized();
  const Eigen::Vector3d n_z = n_x.cross(n_y);
  if (n_z.norm() < 1e-6) return false;
  Eigen::Matrix3d r;
  r << n_x, n_y, n_z;
  pose->tracker_from_tool = Eigen::Isometry3d::Identity();
  pose->tracker_from_tool.linear() = NearestRotation(r);
  pose->tracker_from_tool.translation() = a1;
  // Eq. (21) with the frame as printed (not exactly orthonormal).
  if (tool.tip) pose->tip = r * *tool.tip + a1;
  double max_residual = 0.0;
  pose->fre_mm = Rms(tool, points, pose->tracker_from_tool, &max_residual);
  return max_residual <= options.max_marker_error_mm;
}

// Upper 99.9 % points of the chi-square distribution with 2 and 3 degrees of freedom.
constexpr double kChiSquare2Dof999 = 13.82;
constexpr double kChiSquare3Dof999 = 16.27;

// The triangulated markers as observations for ray_constrained_pose.h, their covariances grown by an
// isotropic allowance_mm; index: the marker of each. False when one has no covariance.
bool PointObservations(const ToolDefinition& tool, const ToolMatch& match,
                       const std::vector<std::optional<Eigen::Vector3d>>& points, double allowance_mm,
                       std::vector<PointObservation>* observed, std::vector<int>* index) {
  observed->clear();
  index->clear();
  for (std::size_t m = 0; m < points.size(); ++m) {
    if (!points[m]) continue;
    if (m >= match.markers.size() || match.markers[m].covariance.isZero()) return false;
    observed->push_back({tool.markers[m], *points[m],
                         match.markers[m].covariance + allowance_mm * allowance_mm * Eigen::Matrix3d::Identity()});
    index->push_back(static_cast<int>(m));
  }
  return true;
}

// The markers seen by one camera only, as rays.
std::vector<RayObservation> RayObservations(const ToolDefinition& tool, const ToolMatch& match) {
  std::vector<RayObservation> rays;
  for (std::size_t m = 0; m < match.markers.size() && m < tool.markers.size(); ++m) {
    const MarkerMatch& marker = match.markers[m];
    if (marker.ray && !marker.point)
      rays.push_back({tool.markers[m], marker.ray->origin, marker.ray->direction, marker.ray->sigma_rad});
  }
  return rays;
}

// The rays that agree with where `fit` (of the triangulated markers) puts their markers: within the
// 99.9 % bound (2 degrees of freedom) of the ray's and that prediction's errors across the line of
// sight. A detection pulled off centre (a glint touching the sphere) fails this.
std::vector<RayObservation> AgreeingRays(const RayConstrainedPose& fit, const std::vector<RayObservation>& rays) {
  std::vector<RayObservation> agreeing;
  for (const RayObservation& ray : rays) {
    const Eigen::Vector3d x = fit.tracker_from_tool * ray.model - ray.origin;
    const Eigen::Matrix3d across = Eigen::Matrix3d::Identity() - ray.direction * ray.direction.transpose();
    const double depth = x.dot(ray.direction);
    const double predicted_var = 0.5 * (across * CarriedPointCovariance(fit, ray.model) * across).trace();
    const double ray_sigma_mm = ray.sigma_rad * depth;
    if (depth > 0.0 && (across * x).squaredNorm() <= kChiSquare2Dof999 * (ray_sigma_mm * ray_sigma_mm + predicted_var))
      agreeing.push_back(ray);
  }
  return agreeing;
}

// The markers checked before the final fit (Baarda's data snooping). In the generalized least-squares
// fit of the triangulated markers and the markers seen by one camera (rays), every observation's
// residual is tested against its own covariance in that fit, C_i - J_i H^-1 J_i^T (the studentized
// residual: chi-square with 3 degrees of freedom for a triangulated marker, 2 across a ray, when it is
// good; for known covariances the same as testing it against where the other observations put it).
// The worst beyond its 99.9 % bound, point or ray, is dropped and the test repeated. Covariances and
// rays carry the allowance marker_model_sigma_mm. Neither kind is trusted over the other: four
// triangulated markers with one 0.9 mm off along its line of sight fit each other well enough, and
// only the two rays of the same tool show which one is off. `rays` receives the rays kept and `checked`
// the pose of the last fit of everything kept. False when an observation must go but too few markers
// would remain: unsure, not visible. True with nothing dropped and no rays when a covariance is missing.
bool CheckMarkers(const ToolDefinition& tool, const ToolMatch& match, const PoseOptions& options,
                  const Eigen::Isometry3d& initial, std::vector<std::optional<Eigen::Vector3d>>& points,
                  std::vector<RayObservation>* rays, bool* dropped, Eigen::Isometry3d* checked) {
  *dropped = false;
  *checked = initial;
  *rays = RayObservations(tool, match);
  std::vector<PointObservation> observed;
  std::vector<int> index;
  if (!PointObservations(tool, match, points, 0.0, &observed, &index)) {
    rays->clear();
    return true;
  }
  if (!options.reject_marker_outliers) {
    // Without the test, the rays are still checked against the triangulated markers.
    const auto from_points = FitPoseWithRays(observed, {}, initial);
    *rays = from_points ? AgreeingRays(*from_points, *rays) : std::vector<RayObservation>{};
    return true;
  }
  const double allowance = options.marker_model_sigma_mm;
  Eigen::Isometry3d start = initial;
  while (true) {
    PointObservations(tool, match, points, allowance, &observed, &index);
    const int n = static_cast<int>(observed.size());
    if (n <= 3 && rays->empty()) return true;  // nothing to test with
    std::vector<RayObservation> loose_rays = *rays;
    for (RayObservation& ray : loose_rays) ray.allowance_mm = allowance;
    const auto fit = FitPoseWithRays(observed, loose_rays, start);
    if (!fit) {
      rays->clear();
      return true;
    }
    *checked = fit->tracker_from_tool;
    int worst = -1;  // < n: a point; >= n: ray worst - n
    double worst_ratio = 1.0;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d r = observed[i].point - fit->tracker_from_tool * observed[i].model;
      const Eigen::Matrix3d residual_cov = observed[i].covariance - CarriedPointCovariance(*fit, observed[i].model);
      const double ratio = r.dot(residual_cov.ldlt().solve(r)) / kChiSquare3Dof999;
      if (ratio > worst_ratio) {
        worst_ratio = ratio;
        worst = i;
      }
    }
    for (std::size_t k = 0; k < loose_rays.size(); ++k) {
      const RayObservation& ray = loose_rays[k];
      const Eigen::Vector3d x = fit->tracker_from_tool * ray.model - ray.origin;
      Eigen::Matrix<double, 3, 2> across;  // a basis across the line of sight
      across.col(0) = ray.direction.unitOrthogonal();
      across.col(1) = ray.direction.cross(across.col(0));
      const Eigen::Vector2d r = across.transpose() * x;
      const double depth = x.dot(ray.direction);
      const double variance = ray.sigma_rad * depth * ray.sigma_rad * depth + allowance * allowance;
      const Eigen::Matrix2d residual_cov = variance * Eigen::Matrix2d::Identity() -
                                           across.transpose() * CarriedPointCovariance(*fit, ray.model) * across;
      const double ratio = r.dot(residual_cov.ldlt().solve(r)) / kChiSquare2Dof999;
      if (ratio > worst_ratio) {
        worst_ratio = ratio;
        worst = n + static_cast<int>(k);
      }
    }
    if (worst < 0) return true;
    const int rays_left = static_cast<int>(rays->size()) - (worst >= n ? 1 : 0);
    const int points_left = n - (worst < n ? 1 : 0);
    if (points_left < 3 || points_left + rays_left < MinVisible(tool)) return false;
    if (worst < n) {
      points[index[worst]].reset();
      *dropped = true;
    } else {
      rays->erase(rays->begin() + (worst - n));
    }
    start = fit->tracker_from_tool;
  }
}

// Refit with the agreeing rays (ray_constrained_pose.h), dropping any ray the pose puts beyond the
// marker gate. Returns the tip's covariance from that fit; nullopt (pose unchanged) without rays.
std::optional<Eigen::Matrix3d> RefineWithRays(const ToolDefinition& tool, const ToolMatch& match,
                                              const std::vector<std::optional<Eigen::Vector3d>>& points,
                                              std::vector<RayObservation> rays, const PoseOptions& options,
                                              ToolPose* pose, int* rays_used) {
  *rays_used = 0;
  std::vector<PointObservation> observed;
  std::vector<int> index;
  if (rays.empty() || !PointObservations(tool, match, points, 0.0, &observed, &index)) return std::nullopt;
  while (!rays.empty()) {
    const auto fit = FitPoseWithRays(observed, rays, pose->tracker_from_tool);
    if (!fit) return std::nullopt;
    const auto worst = std::max_element(fit->ray_residuals_mm.begin(), fit->ray_residuals_mm.end());
    if (*worst > options.max_marker_error_mm) {
      rays.erase(rays.begin() + (worst - fit->ray_residuals_mm.begin()));
      continue;
    }
    pose->tracker_from_tool = fit->tracker_from_tool;
    *rays_used = static_cast<int>(rays.size());
    double sum_sq = 0.0;
    for (double r : fit->point_residuals_mm) sum_sq += r * r;
    pose->fre_mm = std::sqrt(sum_sq / fit->point_residuals_mm.size());
    if (!tool.tip) return Eigen::Matrix3d::Zero();
    return CarriedPointCovariance(*fit, *tool.tip);
  }
  return std::nullopt;
}

// The tool not visible, with the markers that were matched still listed.
ToolPose NotVisible(const ToolDefinition& tool, const std::vector<std::optional<Eigen::Vector3d>>& markers) {
  ToolPose hidden;
  hidden.name = tool.name;
  hidden.dof = tool.dof;
  hidden.markers = markers;
  return hidden;
}

void Transform(const Eigen::Isometry3d& new_from_old, ToolPose* pose) {
  pose->tracker_from_tool = new_from_old * pose->tracker_from_tool;
  if (pose->tip) pose->tip = new_from_old * *pose->tip;
  for (auto& m : pose->markers)
    if (m) m = new_from_old * *m;
}

}  // namespace

ToolPose EstimateToolPose(const ToolDefinition& tool, const ToolMatch& match,
                          const PoseOptions& options) {
  ToolPose pose;
  pose.name = tool.name;
  pose.dof = tool.dof;
  pose.markers.assign(tool.markers.size(), std::nullopt);
  for (std::size_t m = 0; m < match.markers.size() && m < tool.markers.size(); ++m)
    if (match.markers[m].point && match.markers[m].point->allFinite())
      pose.markers[m] = match.markers[m].point;
  std::vector<std::optional<Eigen::Vector3d>> points = pose.markers;
  std::vector<double> weights(points.size(), 1.0);  // what the rigid fit used, per marker
  // A 5-DOF tool: the axis fit with per-marker gating only (the ray and outlier tests need a full pose).
  const bool full_pose = tool.dof == 6;
  bool ok = options.method == PoseMethod::kPaperFrame && full_pose ? PaperPose(tool, points, options, &pose)
                                                      : RigidPose(tool, match, points, options, &pose, &weights);
  std::vector<RayObservation> rays;
  bool needs_rays = false;
  if (ok && options.method == PoseMethod::kRigidFit && full_pose) {
    bool dropped = false;
    Eigen::Isometry3d checked;
    ok = CheckMarkers(tool, match, options, pose.tracker_from_tool, points, &rays, &dropped, &checked);
    if (ok && dropped && !RigidPose(tool, match, points, options, &pose, &weights)) {
      // The triangulated markers left cannot fix the pose alone (three in a line, as the paper tools'
      // A1, A2, A6): the rays do, starting from the checked fit. RefineWithRays below must then use at
      // least one, or the tool is not visible.
      ok = !rays.empty();
      needs_rays = true;
      pose.tracker_from_tool = checked;
    }
  }
  if (!ok || pose.fre_mm > options.max_fre_mm || !pose.tracker_from_tool.matrix().allFinite())
    return NotVisible(tool, pose.markers);
  pose.visible = true;
  pose.markers = points;  // without the markers the gate dropped
  int rays_used = 0;
  const std::optional<Eigen::Matrix3d> ray_tip_covariance =
      options.method == PoseMethod::kRigidFit && full_pose ? RefineWithRays(tool, match, points, rays, options, &pose, &rays_used)
                                              : std::nullopt;
  int point_count = 0;
  for (const auto& p : points) point_count += p.has_value();
  // Markers seen by one camera were needed to reach the minimum and did not agree with the others.
  if (point_count + rays_used < MinVisible(tool) || (needs_rays && rays_used == 0))
    return NotVisible(tool, pose.markers);
  if (tool.tip && !pose.tip) pose.tip = pose.tracker_from_tool * *tool.tip;
  if (tool.tip && options.method == PoseMethod::kRigidFit) {
    std::vector<Eigen::Vector3d> fitted;
    std::vector<Eigen::Matrix3d> covariances;
    std::vector<double> fit_weights;
    bool known = !ray_tip_covariance;
    for (std::size_t m = 0; m < points.size() && known; ++m)
      if (points[m]) {
        known = known && m < match.markers.size() && !match.markers[m].covariance.isZero();
        if (!known) break;
        fitted.push_back(pose.tracker_from_tool * tool.markers[m]);
        covariances.push_back(match.markers[m].covariance);
        fit_weights.push_back(weights[m]);
      }
    const auto tip_covariance =
        ray_tip_covariance ? ray_tip_covariance
                           : !known ? std::nullopt
                           : full_pose ? PredictTargetCovariance(fitted, covariances, *pose.tip, fit_weights)
                                       : PredictAxisTargetCovariance(fitted, covariances, *pose.tip, fit_weights);
    if (tip_covariance) pose.tip_error_mm = std::sqrt(std::max(tip_covariance->trace(), 0.0));
    if (tip_covariance && options.max_tip_error_mm > 0.0 && pose.tip_error_mm > options.max_tip_error_mm)
      return NotVisible(tool, pose.markers);
  }
  return pose;
}

TrackedFrame BuildTrackedFrame(const std::vector<ToolDefinition>& tools, const FrameMatches& matches,
                               const PoseOptions& options, const std::string& frame_name,
                               double timestamp) {
  int reference = -1;
  if (options.reference_tool) {
    for (std::size_t t = 0; t < tools.size(); ++t)
      if (tools[t].name == *options.reference_tool) reference = static_cast<int>(t);
    if (reference < 0)
      throw std::invalid_argument("reference tool '" + *options.reference_tool +
                                  "' is not one of the configured tools");
    if (tools[reference].dof == 5)
      throw std::invalid_argument("reference tool '" + *options.reference_tool +
                                  "' is a 5-DOF tool: its roll is unknown, so no frame can be expressed in it");
  }
  TrackedFrame frame;
  frame.frame = frame_name;
  frame.timestamp = timestamp;
  frame.stray_markers = matches.stray_markers;
  frame.tools.reserve(tools.size());
  for (std::size_t t = 0; t < tools.size(); ++t) {
    const ToolMatch* match = nullptr;
    for (const ToolMatch& m : matches.tools)
      if (m.tool == static_cast<int>(t)) match = &m;
    if (match) {
      frame.tools.push_back(EstimateToolPose(tools[t], *match, options));
    } else {
      ToolPose hidden;
      hidden.name = tools[t].name;
      hidden.dof = tools[t].dof;
      hidden.markers.assign(tools[t].markers.size(), std::nullopt);
      frame.tools.push_back(hidden);
    }
  }
  if (reference >= 0) {
    const ToolPose reference_pose = frame.tools[reference];
    if (!reference_pose.visible) {
      // Nothing can be expressed relative to a reference that is not seen.
      for (ToolPose& pose : frame.tools) {
        pose.visible = false;
        pose.tip.reset();
        pose.fre_mm = 0.0;
        for (auto& m : pose.markers) m.reset();
      }
      frame.stray_markers.clear();
    } else {
      const Eigen::Isometry3d reference_from_tracker = reference_pose.tracker_from_tool.inverse();
      for (ToolPose& pose : frame.tools) {
        if (pose.visible) {
          Transform(reference_from_tracker, &pose);
        } else {
          for (auto& m : pose.markers)
            if (m) m = reference_from_tracker * *m;
        }
      }
      for (auto& p : frame.stray_markers) p = reference_from_tracker * p;
    }
  }
  return frame;
}

}  // namespace nir
