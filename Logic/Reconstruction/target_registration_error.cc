// Target error propagation through a rigid fit; see target_registration_error.h.
#include "Reconstruction/target_registration_error.h"

#include <Eigen/Dense>

namespace nir {
namespace {

// d(p + w x p + t) / d(w, t) at w = t = 0.
Eigen::Matrix<double, 3, 6> PointJacobian(const Eigen::Vector3d& p) {
  Eigen::Matrix<double, 3, 6> j;
  j.leftCols<3>() << 0.0, p.z(), -p.y(), -p.z(), 0.0, p.x(), p.y(), -p.x(), 0.0;  // -[p]x
  j.rightCols<3>().setIdentity();
  return j;
}

}  // namespace

std::optional<Eigen::Matrix3d> PredictTargetCovariance(const std::vector<Eigen::Vector3d>& fitted_markers,
                                                       const std::vector<Eigen::Matrix3d>& marker_covariances,
                                                       const Eigen::Vector3d& target,
                                                       const std::vector<double>& weights) {
  const std::size_t n = fitted_markers.size();
  if (n < 3 || marker_covariances.size() != n || (!weights.empty() && weights.size() != n)) return std::nullopt;
  // Rotations about the markers' centroid keep the normal equations well scaled.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : fitted_markers) centroid += p;
  centroid /= static_cast<double>(n);
  auto weight = [&](std::size_t i) { return weights.empty() ? 1.0 : weights[i]; };
  Eigen::Matrix<double, 6, 6> normal = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 6> noise = Eigen::Matrix<double, 6, 6>::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Matrix<double, 3, 6> j = PointJacobian(fitted_markers[i] - centroid);
    normal += weight(i) * j.transpose() * j;
    noise += weight(i) * weight(i) * j.transpose() * marker_covariances[i] * j;
  }
  Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(normal);
  lu.setThreshold(1e-9);
  if (lu.rank() < 6) return std::nullopt;  // collinear markers: rotation about their line is free
  const Eigen::Matrix<double, 6, 6> inverse = lu.inverse();
  const Eigen::Matrix<double, 6, 6> parameters = inverse * noise * inverse;
  const Eigen::Matrix<double, 3, 6> jt = PointJacobian(target - centroid);
  return Eigen::Matrix3d(jt * parameters * jt.transpose());
}

std::optional<Eigen::Matrix3d> PredictAxisTargetCovariance(const std::vector<Eigen::Vector3d>& fitted_markers,
                                                           const std::vector<Eigen::Matrix3d>& marker_covariances,
                                                           const Eigen::Vector3d& target,
                                                           const std::vector<double>& weights) {
  const std::size_t n = fitted_markers.size();
  if (n < 2 || marker_covariances.size() != n || (!weights.empty() && weights.size() != n)) return std::nullopt;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : fitted_markers) centroid += p / static_cast<double>(n);
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : fitted_markers) scatter += (p - centroid) * (p - centroid).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);
  const Eigen::Vector3d line = eigen.eigenvectors().col(2);
  if (!(eigen.eigenvalues()(2) > 1e-12)) return std::nullopt;  // the markers coincide
  for (const auto& p : fitted_markers)
    if (((p - centroid) - (p - centroid).dot(line) * line).norm() > 1.0) return std::nullopt;  // not a line
  const Eigen::Vector3d u = line.unitOrthogonal(), v = line.cross(u);
  auto jacobian = [&](const Eigen::Vector3d& p) {
    const Eigen::Matrix<double, 3, 6> full = PointJacobian(p);
    Eigen::Matrix<double, 3, 5> j;
    j.col(0) = full.leftCols<3>() * u;
    j.col(1) = full.leftCols<3>() * v;
    j.rightCols<3>().setIdentity();
    return j;
  };
  auto weight = [&](std::size_t i) { return weights.empty() ? 1.0 : weights[i]; };
  Eigen::Matrix<double, 5, 5> normal = Eigen::Matrix<double, 5, 5>::Zero();
  Eigen::Matrix<double, 5, 5> noise = Eigen::Matrix<double, 5, 5>::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Matrix<double, 3, 5> j = jacobian(fitted_markers[i] - centroid);
    normal += weight(i) * j.transpose() * j;
    noise += weight(i) * weight(i) * j.transpose() * marker_covariances[i] * j;
  }
  Eigen::FullPivLU<Eigen::Matrix<double, 5, 5>> lu(normal);
  lu.setThreshold(1e-9);
  if (lu.rank() < 5) return std::nullopt;
  const Eigen::Matrix<double, 5, 5> inverse = lu.inverse();
  const Eigen::Matrix<double, 3, 5> jt = jacobian(target - centroid);
  return Eigen::Matrix3d(jt * inverse * noise * inverse * jt.transpose());
}

}  // namespace nir
