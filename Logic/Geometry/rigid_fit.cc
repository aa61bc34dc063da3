// Weighted least-squares rigid motion: Kabsch 1976; Arun, Huang & Blostein 1987; Umeyama 1991 (the
// determinant correction that rules out reflections).
#include "Geometry/rigid_fit.h"

#include <Eigen/SVD>
#include <cmath>
#include <stdexcept>
#include <string>

namespace nir {
namespace {

// Second-largest over largest singular value of the centred point spread: ~0 for collinear points.
double Planarity(const Eigen::Matrix3d& scatter) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(scatter);
  const Eigen::Vector3d s = svd.singularValues();
  return s(0) > 0.0 ? s(1) / s(0) : 0.0;
}

}  // namespace

RigidFitResult FitRigid(const std::vector<Eigen::Vector3d>& source,
                        const std::vector<Eigen::Vector3d>& target,
                        const std::vector<double>& weights) {
  const std::size_t n = source.size();
  if (n != target.size()) {
    throw std::invalid_argument("rigid fit: " + std::to_string(n) + " source points but " +
                                std::to_string(target.size()) + " target points");
  }
  if (!weights.empty() && weights.size() != n) {
    throw std::invalid_argument("rigid fit: " + std::to_string(weights.size()) + " weights for " +
                                std::to_string(n) + " points");
  }
  if (n < 3) throw std::invalid_argument("rigid fit needs at least 3 points, got " + std::to_string(n));
  double weight_sum = 0.0;
  int positive = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!source[i].allFinite() || !target[i].allFinite()) {
      throw std::invalid_argument("rigid fit: point " + std::to_string(i) + " is not finite");
    }
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!(w >= 0.0) || !std::isfinite(w)) {
      throw std::invalid_argument("rigid fit: weight " + std::to_string(i) + " is negative or not finite");
    }
    weight_sum += w;
    positive += w > 0.0;
  }
  if (positive < 3) throw std::invalid_argument("rigid fit needs at least 3 points with positive weight");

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
    throw std::invalid_argument("rigid fit: source points are collinear or coincident");
  }
  if (Planarity(target_scatter) < kMinPlanarity) {
    throw std::invalid_argument("rigid fit: target points are collinear or coincident");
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
