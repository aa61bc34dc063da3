// 5-DOF pose of collinear markers (see axis_pose.h): the 1-D case of the least-squares rigid fit
// (Arun, Huang & Blostein 1987) and the roll rule that makes the published transform deterministic.
#include "Geometry/axis_pose.h"

#include <cmath>

namespace nir {

double OffLineDistance(const std::vector<Eigen::Vector3d>& points) {
  std::size_t ia = 0, ib = 0;
  double best = 0.0;
  for (std::size_t a = 0; a < points.size(); ++a)
    for (std::size_t b = a + 1; b < points.size(); ++b)
      if (const double d = (points[a] - points[b]).norm(); d > best) best = d, ia = a, ib = b;
  if (best <= 0.0) return 0.0;
  const Eigen::Vector3d axis = (points[ib] - points[ia]) / best;
  double off_line = 0.0;
  for (const auto& p : points) off_line = std::max(off_line, (p - points[ia]).cross(axis).norm());
  return off_line;
}

Eigen::Matrix3d AxisRotation(const Eigen::Vector3d& axis) {
  const Eigen::Vector3d z = axis.normalized();
  const double near_view_axis = std::cos(M_PI / 180.0);
  const Eigen::Vector3d toward = std::abs(z.z()) > near_view_axis ? Eigen::Vector3d(0, -1, 0) : Eigen::Vector3d(0, 0, -1);
  const Eigen::Vector3d x = (toward - toward.dot(z) * z).normalized();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return r;
}

std::optional<RigidFitResult> TryFitAxisPose(const std::vector<Eigen::Vector3d>& source,
                                             const std::vector<Eigen::Vector3d>& target,
                                             const std::vector<double>& weights, std::string* problem) {
  const auto fail = [problem](const std::string& reason) -> std::optional<RigidFitResult> {
    if (problem) *problem = "axis fit: " + reason;
    return std::nullopt;
  };
  const std::size_t n = source.size();
  if (n != target.size()) return fail("source and target sizes differ");
  if (!weights.empty() && weights.size() != n) return fail("one weight per point needed");
  if (n < 2) return fail("needs at least 2 points");
  double w_sum = 0.0, z_mean = 0.0;
  Eigen::Vector3d t_mean = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!source[i].allFinite() || !target[i].allFinite() || !(w >= 0.0) || !std::isfinite(w))
      return fail("point " + std::to_string(i) + " or its weight is not finite");
    w_sum += w;
    z_mean += w * source[i].z();
    t_mean += w * target[i];
  }
  if (!(w_sum > 0.0)) return fail("no positive weight");
  z_mean /= w_sum;
  t_mean /= w_sum;
  // Maximise d . sum w_i b_i a_i over unit d (b_i centred spacing, a_i centred point).
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();
  double spread = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    const double b = source[i].z() - z_mean;
    direction += w * b * (target[i] - t_mean);
    spread += w * b * b;
  }
  if (spread < 1e-6 || direction.norm() < 1e-9) return fail("the points do not span the axis");
  RigidFitResult result;
  result.target_from_source.linear() = AxisRotation(direction);
  const Eigen::Vector3d d = result.target_from_source.linear().col(2);
  result.target_from_source.translation() = t_mean - z_mean * d;
  double sum_sq = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d on_axis(0.0, 0.0, source[i].z());
    const double r = (result.target_from_source * on_axis - target[i]).norm();
    result.residuals.push_back(r);
    sum_sq += r * r;
  }
  result.rms_mm = std::sqrt(sum_sq / n);
  return result;
}

std::optional<Eigen::Isometry3d> AxisFrameOfCollinear(const std::vector<Eigen::Vector3d>& markers) {
  if (markers.size() < 2 || OffLineDistance(markers) > kCollinearToleranceMm) return std::nullopt;
  std::size_t far = 0;
  for (std::size_t i = 1; i < markers.size(); ++i)
    if ((markers[i] - markers[0]).norm() > (markers[far] - markers[0]).norm()) far = i;
  if ((markers[far] - markers[0]).norm() <= 0.0) return std::nullopt;
  const Eigen::Vector3d z = (markers[far] - markers[0]).normalized();
  Eigen::Isometry3d file_from_axis = Eigen::Isometry3d::Identity();
  // Shortest rotation taking +Z onto the line: the identity when the markers already lie along Z.
  file_from_axis.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), z).toRotationMatrix();
  file_from_axis.translation() = markers[0] - markers[0].dot(z) * z;  // foot of the origin on the line
  return file_from_axis;
}

}  // namespace nir
