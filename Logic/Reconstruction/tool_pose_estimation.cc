// Tool pose from matched markers: least-squares rigid fit (Arun, Huang & Blostein 1987, via
// Geometry/rigid_fit.h) with per-marker gating, or the paper's frame of eq. (18)-(21) (Wang, Zhong &
// Zhu 2022, sec. 2.6); tip, FRE and the reference-tool re-expression.
#include "Reconstruction/tool_pose_estimation.h"

#include "Reconstruction/target_registration_error.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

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
    if (static_cast<int>(source.size()) < MinVisible(tool)) return false;
    if (!all_weighted) weights.clear();
    RigidFitResult fit;
    try {
      fit = FitRigid(source, target, weights);
    } catch (const std::invalid_argument&) {
      return false;
    }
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
  pose.markers.assign(tool.markers.size(), std::nullopt);
  for (std::size_t m = 0; m < match.markers.size() && m < tool.markers.size(); ++m)
    if (match.markers[m].point && match.markers[m].point->allFinite())
      pose.markers[m] = match.markers[m].point;
  std::vector<std::optional<Eigen::Vector3d>> points = pose.markers;
  std::vector<double> weights(points.size(), 1.0);  // what the rigid fit used, per marker
  const bool ok = options.method == PoseMethod::kPaperFrame ? PaperPose(tool, points, options, &pose)
                                                            : RigidPose(tool, match, points, options, &pose, &weights);
  if (!ok || pose.fre_mm > options.max_fre_mm || !pose.tracker_from_tool.matrix().allFinite()) {
    ToolPose hidden;
    hidden.name = tool.name;
    hidden.markers = pose.markers;
    return hidden;
  }
  pose.visible = true;
  pose.markers = points;  // without the markers the gate dropped
  if (tool.tip && !pose.tip) pose.tip = pose.tracker_from_tool * *tool.tip;
  if (tool.tip && options.method == PoseMethod::kRigidFit) {
    std::vector<Eigen::Vector3d> fitted;
    std::vector<Eigen::Matrix3d> covariances;
    std::vector<double> fit_weights;
    bool known = true;
    for (std::size_t m = 0; m < points.size(); ++m)
      if (points[m]) {
        known = known && m < match.markers.size() && !match.markers[m].covariance.isZero();
        if (!known) break;
        fitted.push_back(pose.tracker_from_tool * tool.markers[m]);
        covariances.push_back(match.markers[m].covariance);
        fit_weights.push_back(weights[m]);
      }
    const auto tip_covariance =
        known ? PredictTargetCovariance(fitted, covariances, *pose.tip, fit_weights) : std::nullopt;
    if (tip_covariance) pose.tip_error_mm = std::sqrt(std::max(tip_covariance->trace(), 0.0));
    if (tip_covariance && options.max_tip_error_mm > 0.0 && pose.tip_error_mm > options.max_tip_error_mm) {
      ToolPose hidden;
      hidden.name = tool.name;
      hidden.markers = pose.markers;
      return hidden;
    }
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
