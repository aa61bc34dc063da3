// Weighted least-squares rigid motion: Kabsch 1976; Arun, Huang & Blostein 1987; Umeyama 1991 (the
// determinant correction that rules out reflections).
#include "Geometry/rigid_fit.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace nir {
namespace {

// Second-largest over largest eigenvalue of the centred point spread (symmetric, positive
// semi-definite: its eigenvalues are its singular values): ~0 for collinear points. Closed-form 3x3
// eigenvalues (Eigen's computeDirect), several times cheaper than an SVD.
double Planarity(const Eigen::Matrix3d& scatter) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  eigen.computeDirect(scatter, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d s = eigen.eigenvalues();  // ascending
  return s(2) > 0.0 ? std::max(s(1), 0.0) / s(2) : 0.0;
}

}  // namespace

std::optional<RigidFitResult> TryFitRigid(const std::vector<Eigen::Vector3d>& source,
                                          const std::vector<Eigen::Vector3d>& target,
                                          const std::vector<double>& weights, std::string* problem) {
  // Degenerate input: the reason (built only when asked for), and no fit.
  const auto fail = [problem](auto&& reason) -> std::optional<RigidFitResult> {
    if (problem) *problem = reason();
    return std::nullopt;
  };
  const std::size_t n = source.size();
  if (n != target.size()) {
    return fail([&] { return std::string("rigid fit: " + std::to_string(n) + " source points but " +
                                std::to_string(target.size()) + " target points"); });
  }
  if (!weights.empty() && weights.size() != n) {
    return fail([&] { return std::string("rigid fit: " + std::to_string(weights.size()) + " weights for " +
                                std::to_string(n) + " points"); });
  }
  if (n < 3) return fail([&] { return std::string("rigid fit needs at least 3 points, got " + std::to_string(n)); });
  double weight_sum = 0.0;
  int positive = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!source[i].allFinite() || !target[i].allFinite()) {
      return fail([&] { return std::string("rigid fit: point " + std::to_string(i) + " is not finite"); });
    }
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!(w >= 0.0) || !std::isfinite(w)) {
      return fail([&] { return std::string("rigid fit: weight " + std::to_string(i) + " is negative or not finite"); });
    }
    weight_sum += w;
    positive += w > 0.0;
  }
  if (positive < 3) return fail([&] { return std::string("rigid fit needs at least 3 points with positive weight"); });

  Eigen::Vector3d source_mean = Eigen::Vector3d::Zero(), target_mean = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    source_mean += w * source[i];
    target_mean += w * target[i];
  }
  source_mean /= weight_sum;
  target_mean /= weight_sum;
  Eigen::Matrix3d cross = Eigen::Matrix3d::Zero(), source_scatter = Eigen::Matrix3d::Zero(),
                  target_scatter = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    const Eigen::Vector3d s = source[i] - source_mean, t = target[i] - target_mean;
    cross += w * t * s.transpose();
    source_scatter += w * s * s.transpose();
    target_scatter += w * t * t.transpose();
  }
  // Collinear (or coincident) points leave the rotation about their line undetermined.
  constexpr double kMinPlanarity = 1e-8;
  if (Planarity(source_scatter) < kMinPlanarity) {
    return fail([&] { return std::string("rigid fit: source points are collinear or coincident"); });
  }
  if (Planarity(target_scatter) < kMinPlanarity) {
    return fail([&] { return std::string("rigid fit: target points are collinear or coincident"); });
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cross, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) d(2, 2) = -1.0;
  RigidFitResult result;
  const Eigen::Matrix3d rotation = svd.matrixU() * d * svd.matrixV().transpose();
  result.target_from_source.linear() = rotation;
  result.target_from_source.translation() = target_mean - rotation * source_mean;
  double sum_squares = 0.0;
  result.residuals.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    result.residuals[i] = (target[i] - result.target_from_source * source[i]).norm();
    const double w = weights.empty() ? 1.0 : weights[i];
    sum_squares += w * result.residuals[i] * result.residuals[i];
  }
  result.rms_mm = std::sqrt(sum_squares / weight_sum);
  return result;
}

}  // namespace nir

namespace nir {

std::optional<RigidFitResult> TryFitRigidTriangle(const std::array<Eigen::Vector3d, 3>& source,
                                                  const std::array<Eigen::Vector3d, 3>& target,
                                                  std::string* problem) {
  const auto fail = [problem](auto&& reason) -> std::optional<RigidFitResult> {
    if (problem) *problem = reason();
    return std::nullopt;
  };
  for (int i = 0; i < 3; ++i)
    if (!source[i].allFinite() || !target[i].allFinite())
      return fail([&] { return std::string("rigid fit: point " + std::to_string(i) + " is not finite"); });
  const Eigen::Vector3d source_mean = (source[0] + source[1] + source[2]) / 3.0;
  const Eigen::Vector3d target_mean = (target[0] + target[1] + target[2]) / 3.0;
  const Eigen::Vector3d source_cross = (source[1] - source[0]).cross(source[2] - source[0]);
  const Eigen::Vector3d target_cross = (target[1] - target[0]).cross(target[2] - target[0]);
  // Same degeneracy test as FitRigid's, on the triangle's area against its longest side.
  auto degenerate = [](const std::array<Eigen::Vector3d, 3>& p, const Eigen::Vector3d& cross) {
    const double longest_sq = std::max({(p[1] - p[0]).squaredNorm(), (p[2] - p[0]).squaredNorm(),
                                        (p[2] - p[1]).squaredNorm()});
    return !(cross.squaredNorm() > 1e-8 * longest_sq * longest_sq);
  };
  if (degenerate(source, source_cross))
    return fail([&] { return std::string("rigid fit: source points are collinear or coincident"); });
  if (degenerate(target, target_cross))
    return fail([&] { return std::string("rigid fit: target points are collinear or coincident"); });
  const Eigen::Vector3d n_source = source_cross.normalized(), n_target = target_cross.normalized();
  // Turn the source plane onto the target plane (the shortest rotation between the normals) ...
  const Eigen::Matrix3d onto_plane = Eigen::Quaterniond::FromTwoVectors(n_source, n_target).toRotationMatrix();
  // ... then about the target normal by the least-squares angle.
  double sin_sum = 0.0, cos_sum = 0.0;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d a = onto_plane * (source[i] - source_mean), b = target[i] - target_mean;
    sin_sum += a.cross(b).dot(n_target);
    cos_sum += a.dot(b);
  }
  const Eigen::Matrix3d rotation =
      Eigen::AngleAxisd(std::atan2(sin_sum, cos_sum), n_target).toRotationMatrix() * onto_plane;
  RigidFitResult result;
  result.target_from_source.linear() = rotation;
  result.target_from_source.translation() = target_mean - rotation * source_mean;
  double sum_sq = 0.0;
  result.residuals.resize(3);
  for (int i = 0; i < 3; ++i) {
    result.residuals[i] = (result.target_from_source * source[i] - target[i]).norm();
    sum_sq += result.residuals[i] * result.residuals[i];
  }
  result.rms_mm = std::sqrt(sum_sq / 3.0);
  return result;
}

RigidFitResult FitRigid(const std::vector<Eigen::Vector3d>& source,
                        const std::vector<Eigen::Vector3d>& target,
                        const std::vector<double>& weights) {
  std::string problem;
  std::optional<RigidFitResult> fit = TryFitRigid(source, target, weights, &problem);
  if (!fit) throw std::invalid_argument(problem);
  return std::move(*fit);
}

RigidFitResult FitRigidTriangle(const std::array<Eigen::Vector3d, 3>& source,
                                const std::array<Eigen::Vector3d, 3>& target) {
  std::string problem;
  std::optional<RigidFitResult> fit = TryFitRigidTriangle(source, target, &problem);
  if (!fit) throw std::invalid_argument(problem);
  return std::move(*fit);
}

}  // namespace nir
