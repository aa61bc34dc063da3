// Two-view triangulation: the paper's closed form (eq. 14-17), midpoint (Hartley & Zisserman, "Multiple
// View Geometry", 2nd ed., 12.5), linear DLT (ibid. 12.2) and Lindstrom's niter2 optimal correction
// ("Triangulation made easy", CVPR 2010, Listing 3).
#include "Geometry/triangulation.h"

#include <Eigen/SVD>
#include <cmath>
#include <stdexcept>
#include <string>

namespace nir {
namespace {

struct RayPair {
  Eigen::Vector3d point;  // midpoint of the common perpendicular
  double gap;             // length of the common perpendicular
};

// Rays X = s * d_l (left centre at the origin) and X = c_r + u * d_r, both in the left frame.
RayPair ClosestApproach(const Eigen::Vector2d& xl, const Eigen::Vector2d& xr,
                        const Eigen::Isometry3d& right_from_left) {
  const Eigen::Matrix3d r_t = right_from_left.linear().transpose();
  const Eigen::Vector3d c_r = -r_t * right_from_left.translation();
  const Eigen::Vector3d d_l = xl.homogeneous();
  const Eigen::Vector3d d_r = r_t * xr.homogeneous();
  // Normal equations of min |s d_l - c_r - u d_r|^2.
  const double a = d_l.dot(d_l), b = d_l.dot(d_r), c = d_r.dot(d_r);
  const double e = d_l.dot(c_r), f = d_r.dot(c_r);
  const double den = a * c - b * b;
  double s, u;
  if (std::abs(den) < 1e-15 * a * c) {  // parallel rays: no finite intersection
    s = e / a;
    u = 0.0;
  } else {
    s = (c * e - b * f) / den;
    u = (b * e - a * f) / den;
  }
  const Eigen::Vector3d on_left = s * d_l, on_right = c_r + u * d_r;
  return {0.5 * (on_left + on_right), (on_left - on_right).norm()};
}

Eigen::Vector3d PaperClosedForm(const Eigen::Vector2d& xl, const Eigen::Vector2d& xr,
                                const Eigen::Isometry3d& right_from_left) {
  // Eq. (17) with normalized coordinates (X/f): depth from the right view's x coordinate, or its y
  // coordinate when that is better conditioned (a vertical baseline).
  const Eigen::Matrix3d& r = right_from_left.linear();
  const Eigen::Vector3d t = right_from_left.translation();
  const double row3 = r(2, 0) * xl.x() + r(2, 1) * xl.y() + r(2, 2);
  const double den_x = xr.x() * row3 - (r(0, 0) * xl.x() + r(0, 1) * xl.y() + r(0, 2));
  const double den_y = xr.y() * row3 - (r(1, 0) * xl.x() + r(1, 1) * xl.y() + r(1, 2));
  const double z = std::abs(den_x) >= std::abs(den_y) ? (t.x() - xr.x() * t.z()) / den_x
                                                      : (t.y() - xr.y() * t.z()) / den_y;
  return {z * xl.x(), z * xl.y(), z};
}

Eigen::Vector3d Linear(const Eigen::Vector2d& xl, const Eigen::Vector2d& xr,
                       const Eigen::Isometry3d& right_from_left) {
  Eigen::Matrix<double, 3, 4> p_left = Eigen::Matrix<double, 3, 4>::Zero();
  p_left.leftCols<3>().setIdentity();
  const Eigen::Matrix<double, 3, 4> p_right = right_from_left.matrix().topRows<3>();
  Eigen::Matrix4d a;
  a.row(0) = xl.x() * p_left.row(2) - p_left.row(0);
  a.row(1) = xl.y() * p_left.row(2) - p_left.row(1);
  a.row(2) = xr.x() * p_right.row(2) - p_right.row(0);
  a.row(3) = xr.y() * p_right.row(2) - p_right.row(1);
  Eigen::JacobiSVD<Eigen::Matrix4d> svd(a, Eigen::ComputeFullV);
  const Eigen::Vector4d x = svd.matrixV().col(3);
  return x.head<3>() / x.w();
}

// Lindstrom's niter2 for the constraint a^T E b = 0 (a in the image whose coordinates multiply E from
// the left). Returns the corrected pair.
void LindstromNiter2(const Eigen::Matrix3d& e, Eigen::Vector2d& a, Eigen::Vector2d& b) {
  const Eigen::Vector3d ah = a.homogeneous(), bh = b.homogeneous();
  const Eigen::Matrix2d e_tilde = e.topLeftCorner<2, 2>();
  Eigen::Vector2d n = (e * bh).head<2>();
  Eigen::Vector2d n_prime = (e.transpose() * ah).head<2>();
  const double c = ah.dot(e * bh);
  const double alpha = n.dot(e_tilde * n_prime);
  const double beta = 0.5 * (n.squaredNorm() + n_prime.squaredNorm());
  const double disc = beta * beta - alpha * c;
  if (disc < 0.0 || beta <= 0.0) return;
  const double d = std::sqrt(disc);
  double lambda = c / (beta + d);
  Eigen::Vector2d delta_a = lambda * n, delta_b = lambda * n_prime;
  n -= e_tilde * delta_b;
  n_prime -= e_tilde.transpose() * delta_a;
  const double norm = n.squaredNorm() + n_prime.squaredNorm();
  if (norm <= 0.0) return;
  lambda *= 2.0 * d / norm;
  a -= lambda * n;
  b -= lambda * n_prime;
}

}  // namespace

Eigen::Matrix3d EssentialMatrix(const Eigen::Isometry3d& right_from_left) {
  const Eigen::Vector3d t = right_from_left.translation();
  Eigen::Matrix3d t_cross;
  t_cross << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  return t_cross * right_from_left.linear();
}

double EpipolarDistance(const Eigen::Matrix3d& essential, const Eigen::Vector2d& left_normalized,
                        const Eigen::Vector2d& right_normalized) {
  const Eigen::Vector3d line = essential * left_normalized.homogeneous();
  const double norm = line.head<2>().norm();
  if (norm <= 0.0) return 0.0;
  return right_normalized.homogeneous().dot(line) / norm;
}

TriangulatedPoint Triangulate(const Eigen::Vector2d& left_normalized,
                              const Eigen::Vector2d& right_normalized,
                              const Eigen::Isometry3d& right_from_left, TriangulationMethod method) {
  TriangulatedPoint out;
  const Eigen::Matrix3d e = EssentialMatrix(right_from_left);
  out.epipolar_distance = EpipolarDistance(e, left_normalized, right_normalized);
  const RayPair rays = ClosestApproach(left_normalized, right_normalized, right_from_left);
  out.ray_gap_mm = rays.gap;
  switch (method) {
    case TriangulationMethod::kPaperClosedForm:
      out.point_left = PaperClosedForm(left_normalized, right_normalized, right_from_left);
      break;
    case TriangulationMethod::kMidpoint:
      out.point_left = rays.point;
      break;
    case TriangulationMethod::kLinear:
      out.point_left = Linear(left_normalized, right_normalized, right_from_left);
      break;
    case TriangulationMethod::kOptimal: {
      Eigen::Vector2d right = right_normalized, left = left_normalized;
      LindstromNiter2(e, right, left);  // constraint x_r^T E x_l = 0
      out.point_left = ClosestApproach(left, right, right_from_left).point;
      break;
    }
  }
  const Eigen::Vector3d in_right = right_from_left * out.point_left;
  out.in_front = out.point_left.allFinite() && out.point_left.z() > 0.0 && in_right.z() > 0.0;
  return out;
}

const char* ToString(TriangulationMethod method) {
  switch (method) {
    case TriangulationMethod::kPaperClosedForm: return "paper";
    case TriangulationMethod::kMidpoint: return "midpoint";
    case TriangulationMethod::kLinear: return "linear";
    case TriangulationMethod::kOptimal: return "optimal";
  }
  return "?";
}

TriangulationMethod TriangulationMethodFromString(const std::string& name) {
  if (name == "paper") return TriangulationMethod::kPaperClosedForm;
  if (name == "midpoint") return TriangulationMethod::kMidpoint;
  if (name == "linear") return TriangulationMethod::kLinear;
  if (name == "optimal") return TriangulationMethod::kOptimal;
  throw std::invalid_argument("unknown triangulation method '" + name +
                              "' (paper, midpoint, linear, optimal)");
}

}  // namespace nir
