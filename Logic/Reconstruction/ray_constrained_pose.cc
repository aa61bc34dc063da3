// Gauss-Newton pose from triangulated points and single-view rays (see ray_constrained_pose.h).
#include "Reconstruction/ray_constrained_pose.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

namespace nir {
namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

Eigen::Matrix<double, 3, 6> Jacobian(const Eigen::Vector3d& x, const Eigen::Vector3d& centre) {
  Eigen::Matrix<double, 3, 6> j;
  j << -Skew(x - centre), Eigen::Matrix3d::Identity();
  return j;
}

struct Linearisation {
  Eigen::Matrix<double, 6, 6> h = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  double cost = 0.0;
};

// Normal equations at `pose`; false when a ray's marker lies behind its camera.
bool Linearise(const std::vector<PointObservation>& points, const std::vector<Eigen::Matrix3d>& point_weights,
               const std::vector<RayObservation>& rays, const Eigen::Isometry3d& pose,
               const Eigen::Vector3d& centre, Linearisation* out) {
  *out = {};
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d x = pose * points[i].model;
    const Eigen::Vector3d r = x - points[i].point;
    const Eigen::Matrix3d& w = point_weights[i];
    const Eigen::Matrix<double, 3, 6> j = Jacobian(x, centre);
    out->h += j.transpose() * w * j;
    out->g += j.transpose() * w * r;
    out->cost += r.dot(w * r);
  }
  for (const RayObservation& ray : rays) {
    const Eigen::Vector3d x = pose * ray.model;
    const double depth = (x - ray.origin).dot(ray.direction);
    if (!(depth > 0.0)) return false;
    const Eigen::Matrix3d across = Eigen::Matrix3d::Identity() - ray.direction * ray.direction.transpose();
    const double variance_mm2 = ray.sigma_rad * depth * ray.sigma_rad * depth + ray.allowance_mm * ray.allowance_mm;
    const Eigen::Matrix3d w = across / variance_mm2;
    const Eigen::Vector3d r = x - ray.origin;  // W removes the component along the ray
    const Eigen::Matrix<double, 3, 6> j = Jacobian(x, centre);
    out->h += j.transpose() * w * j;
    out->g += j.transpose() * w * r;
    out->cost += r.dot(w * r);
  }
  return true;
}

}  // namespace

std::optional<RayConstrainedPose> FitPoseWithRays(const std::vector<PointObservation>& points,
                                                  const std::vector<RayObservation>& rays,
                                                  const Eigen::Isometry3d& initial) {
  if (points.size() + rays.size() < 3) return std::nullopt;
  std::vector<Eigen::Matrix3d> point_weights;
  for (const PointObservation& p : points) {
    if (!p.point.allFinite() || !p.model.allFinite()) return std::nullopt;
    Eigen::LDLT<Eigen::Matrix3d> ldlt(p.covariance);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return std::nullopt;
    point_weights.push_back(ldlt.solve(Eigen::Matrix3d::Identity()));
  }
  for (const RayObservation& ray : rays)
    if (!(ray.sigma_rad > 0.0) || !(ray.allowance_mm >= 0.0) || !(std::abs(ray.direction.norm() - 1.0) <= 1e-6) ||
        !ray.origin.allFinite())
      return std::nullopt;  // also NaN

  RayConstrainedPose result;
  result.tracker_from_tool = initial;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : points) centre += initial * p.model;
  for (const auto& r : rays) centre += initial * r.model;
  centre /= static_cast<double>(points.size() + rays.size());
  result.centre = centre;

  Linearisation lin;
  bool converged = false;
  for (int iteration = 0; iteration < 20; ++iteration) {
    if (!Linearise(points, point_weights, rays, result.tracker_from_tool, centre, &lin)) return std::nullopt;
    // Six degrees of freedom must be observed: the smallest eigenvalue well above round-off. (The
    // geometry, hence the rank, does not change over the few iterations: checked once.)
    if (iteration == 0) {
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(lin.h, Eigen::EigenvaluesOnly);
      if (!(eigen.eigenvalues()(0) > 1e-9 * eigen.eigenvalues()(5))) return std::nullopt;
    }
    const Eigen::Matrix<double, 6, 1> step = -lin.h.ldlt().solve(lin.g);
    if (!step.allFinite()) return std::nullopt;
    const Eigen::Vector3d w = step.head<3>(), v = step.tail<3>();
    Eigen::Isometry3d update = Eigen::Isometry3d::Identity();
    if (w.norm() > 0.0) update.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    update.translation() = centre + v - update.linear() * centre;
    result.tracker_from_tool = update * result.tracker_from_tool;
    if (w.norm() < 1e-10 && v.norm() < 1e-7) {
      converged = true;
      break;
    }
  }
  if (!converged) return std::nullopt;
  if (!Linearise(points, point_weights, rays, result.tracker_from_tool, centre, &lin)) return std::nullopt;
  result.covariance = lin.h.ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
  result.cost = lin.cost;
  for (const auto& p : points) result.point_residuals_mm.push_back((result.tracker_from_tool * p.model - p.point).norm());
  for (const auto& r : rays) {
    const Eigen::Vector3d x = result.tracker_from_tool * r.model - r.origin;
    result.ray_residuals_mm.push_back((x - x.dot(r.direction) * r.direction).norm());
  }
  return result;
}

Eigen::Matrix3d CarriedPointCovariance(const RayConstrainedPose& pose, const Eigen::Vector3d& tool_point) {
  const Eigen::Matrix<double, 3, 6> j = Jacobian(pose.tracker_from_tool * tool_point, pose.centre);
  return j * pose.covariance * j.transpose();
}

}  // namespace nir
