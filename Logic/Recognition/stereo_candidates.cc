// Epipolar pairing and triangulation of every candidate (Hartley & Zisserman 9.6, 12.5; Lindstrom 2010
// for the optimal triangulation). The depth uncertainty follows from the disparity error:
// sigma_z = z^2 / (f b) * sigma_disparity (ibid. 12.6, the standard stereo error model).
#include "Recognition/stereo_candidates.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace nir {

Eigen::Matrix3d TriangulationCovariance(const StereoRig& rig, const Eigen::Vector3d& point_left,
                                        double sigma_left_px, double sigma_right_px) {
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  for (int v = 0; v < 2; ++v) {
    const CameraModel& camera = v == 0 ? rig.left : rig.right;
    const Eigen::Matrix3d rotation =
        v == 0 ? Eigen::Matrix3d(Eigen::Matrix3d::Identity()) : Eigen::Matrix3d(rig.right_from_left.linear());
    const Eigen::Vector3d x = v == 0 ? point_left : rig.right_from_left * point_left;
    const Eigen::Vector2d n = x.head<2>() / x.z();
    // d(normalized)/d(point): the pinhole; d(pixel)/d(normalized): the lens, by central differences.
    Eigen::Matrix<double, 2, 3> pinhole;
    pinhole << 1.0 / x.z(), 0.0, -n.x() / x.z(), 0.0, 1.0 / x.z(), -n.y() / x.z();
    constexpr double h = 1e-5;
    Eigen::Matrix2d lens;
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector2d step = Eigen::Vector2d::Unit(k) * h;
      lens.col(k) = (camera.NormalizedToPixel(n + step) - camera.NormalizedToPixel(n - step)) / (2.0 * h);
    }
    const Eigen::Matrix<double, 2, 3> jacobian = lens * pinhole * rotation;
    const double sigma = v == 0 ? sigma_left_px : sigma_right_px;
    information += jacobian.transpose() * jacobian / (sigma * sigma);
  }
  return information.inverse();
}

namespace {

// One pair, its left centre's epipolar line (E x_l) given: the body of FindStereoCandidates' loop.
std::optional<StereoCandidate> PairCandidate(const StereoRig& rig, const MarkerObservation& obs_l,
                                             const MarkerObservation& obs_r, const Eigen::Vector3d& line,
                                             int l, int r, const CandidateOptions& options) {
  const double line_norm = line.head<2>().norm();
  if (line_norm <= 0.0) return std::nullopt;
  const double focal_right = rig.right.focal_px();
  const double distance = std::abs(obs_r.normalized.homogeneous().dot(line)) / line_norm;
  if (distance > options.epipolar_tolerance_px / focal_right) return std::nullopt;
  const TriangulatedPoint tri = Triangulate(obs_l.normalized, obs_r.normalized, rig.right_from_left, options.method);
  if (!tri.in_front || !tri.point_left.allFinite()) return std::nullopt;
  const double z = tri.point_left.z();
  if (z < options.min_depth_mm || z > options.max_depth_mm) return std::nullopt;
  const double sigma_l = obs_l.sigma_px > 0.0 ? obs_l.sigma_px : options.default_sigma_px;
  const double sigma_r = obs_r.sigma_px > 0.0 ? obs_r.sigma_px : options.default_sigma_px;
  const double sigma_disparity = std::hypot(sigma_l, sigma_r);
  StereoCandidate candidate;
  candidate.left = l;
  candidate.right = r;
  candidate.point = tri.point_left;
  candidate.epipolar_px = distance * focal_right;
  candidate.sigma_mm = z * z / (0.5 * (rig.left.focal_px() + focal_right) * rig.baseline_mm()) * sigma_disparity;
  if (options.covariance) candidate.covariance = TriangulationCovariance(rig, tri.point_left, sigma_l, sigma_r);
  return candidate;
}

}  // namespace

std::vector<StereoCandidate> FindStereoCandidates(const StereoRig& rig, const ViewDetections& left,
                                                  const ViewDetections& right,
                                                  const CandidateOptions& options,
                                                  const std::vector<bool>* left_mask,
                                                  const std::vector<bool>* right_mask) {
  std::vector<StereoCandidate> candidates;
  const Eigen::Matrix3d essential = rig.essential();
  for (int l = 0; l < static_cast<int>(left.markers.size()); ++l) {
    if (left_mask && !(*left_mask)[l]) continue;
    const Eigen::Vector3d line = essential * left.markers[l].normalized.homogeneous();
    for (int r = 0; r < static_cast<int>(right.markers.size()); ++r) {
      if (right_mask && !(*right_mask)[r]) continue;
      if (auto candidate = PairCandidate(rig, left.markers[l], right.markers[r], line, l, r, options))
        candidates.push_back(*candidate);
    }
  }
  return candidates;
}

std::optional<StereoCandidate> MakeStereoCandidate(const StereoRig& rig, const ViewDetections& left,
                                                   const ViewDetections& right, int l, int r,
                                                   const CandidateOptions& options) {
  const Eigen::Vector3d line = rig.essential() * left.markers[l].normalized.homogeneous();
  return PairCandidate(rig, left.markers[l], right.markers[r], line, l, r, options);
}

std::vector<Eigen::Vector3d> StrayMarkers(const std::vector<StereoCandidate>& candidates,
                                          std::vector<bool> left_used, std::vector<bool> right_used) {
  std::vector<int> order(candidates.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return candidates[a].epipolar_px < candidates[b].epipolar_px;
  });
  std::vector<Eigen::Vector3d> strays;
  for (int i : order) {
    const StereoCandidate& c = candidates[i];
    if (c.left < 0 || c.right < 0) continue;
    if (c.left >= static_cast<int>(left_used.size()) || c.right >= static_cast<int>(right_used.size()))
      continue;
    if (left_used[c.left] || right_used[c.right]) continue;
    left_used[c.left] = true;
    right_used[c.right] = true;
    strays.push_back(c.point);
  }
  return strays;
}

}  // namespace nir
