// Camera model: OpenCV's distortion model (Brown 1966, Conrady 1919; the paper's eq. 1-3), undistortion by
// Newton's method on the 2-D lens map (Nocedal & Wright, "Numerical Optimization", ch. 11), restricted to the
// disc where the radial polynomial is increasing so the map is one-to-one.
#include "Geometry/camera_model.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace nir {
namespace {

constexpr int kCoefficients = 12;  // k1 k2 p1 p2 k3 k4 k5 k6 s1 s2 s3 s4

// Radial factor N(r2)/D(r2) and its derivative with respect to r2.
struct Radial {
  double factor;
  double derivative;
};

Radial RadialFactor(const std::vector<double>& d, double r2) {
  const double r4 = r2 * r2, r6 = r4 * r2;
  const double n = 1.0 + d[0] * r2 + d[1] * r4 + d[4] * r6;
  const double den = 1.0 + d[5] * r2 + d[6] * r4 + d[7] * r6;
  const double dn = d[0] + 2.0 * d[1] * r2 + 3.0 * d[4] * r4;
  const double dden = d[5] + 2.0 * d[6] * r2 + 3.0 * d[7] * r4;
  return {n / den, (dn * den - n * dden) / (den * den)};
}

}  // namespace

CameraModel::CameraModel(const Eigen::Matrix3d& camera_matrix, std::vector<double> distortion,
                         int width, int height)
    : camera_matrix_(camera_matrix), distortion_as_given_(distortion), width_(width),
      height_(height) {
  if (!camera_matrix.allFinite()) throw std::invalid_argument("camera matrix has non-finite values");
  if (!(fx() > 0.0) || !(fy() > 0.0)) {
    throw std::invalid_argument("camera matrix must have positive focal lengths (fx=" +
                                std::to_string(fx()) + ", fy=" + std::to_string(fy()) + ")");
  }
  if (camera_matrix(1, 0) != 0.0 || camera_matrix(2, 0) != 0.0 || camera_matrix(2, 1) != 0.0 ||
      camera_matrix(2, 2) != 1.0) {
    throw std::invalid_argument("camera matrix must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]]");
  }
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("image size must be positive (" + std::to_string(width) + "x" +
                                std::to_string(height) + ")");
  }
  const std::size_t n = distortion.size();
  if (!(n == 0 || n == 4 || n == 5 || n == 8 || n == 12 || n == 14)) {
    throw std::invalid_argument("distortion must have 0, 4, 5, 8, 12 or 14 coefficients, got " +
                                std::to_string(n));
  }
  for (double c : distortion) {
    if (!std::isfinite(c)) throw std::invalid_argument("distortion has non-finite coefficients");
  }
  if (n == 14 && (distortion[12] != 0.0 || distortion[13] != 0.0)) {
    throw std::invalid_argument("tilted-sensor distortion (tauX, tauY) is not supported");
  }
  distortion_.assign(kCoefficients, 0.0);
  for (std::size_t i = 0; i < std::min<std::size_t>(n, kCoefficients); ++i) distortion_[i] = distortion[i];
  inverse_camera_matrix_ = camera_matrix_.inverse();
  ComputeFoldRadius();
}

void CameraModel::ComputeFoldRadius() {
  // The radial map r -> r * N(r^2)/D(r^2) is increasing near 0; it folds where its derivative
  // N/D + 2 r^2 (N/D)' first reaches zero (or the denominator vanishes). Scan finely, then bisect.
  auto slope = [&](double r) {
    const double r2 = r * r;
    const double den = 1.0 + distortion_[5] * r2 + distortion_[6] * r2 * r2 + distortion_[7] * r2 * r2 * r2;
    if (den <= 1e-9) return -1.0;
    Radial rad = RadialFactor(distortion_, r2);
    return rad.factor + 2.0 * r2 * rad.derivative;
  };
  constexpr double kMaxRadius = 20.0;  // ~87 degrees off axis: beyond any lens we model
  constexpr double kStep = 1e-3;
  fold_radius_ = std::numeric_limits<double>::infinity();
  double previous = 0.0;
  for (double r = kStep; r <= kMaxRadius; r += kStep) {
    if (slope(r) <= 0.0) {
      double lo = previous, hi = r;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        (slope(mid) > 0.0 ? lo : hi) = mid;
      }
      fold_radius_ = lo;
      return;
    }
    previous = r;
  }
}

Eigen::Vector2d CameraModel::Distort(const Eigen::Vector2d& xn) const {
  const auto& d = distortion_;
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y, r4 = r2 * r2;
  const double radial = RadialFactor(d, r2).factor;
  return {x * radial + 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x) + d[8] * r2 + d[9] * r4,
          y * radial + d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y + d[10] * r2 + d[11] * r4};
}

Eigen::Matrix2d CameraModel::DistortJacobian(const Eigen::Vector2d& xn) const {
  const auto& d = distortion_;
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y;
  const Radial rad = RadialFactor(d, r2);
  Eigen::Matrix2d j;
  j(0, 0) = rad.factor + 2.0 * x * x * rad.derivative + 2.0 * d[2] * y + 6.0 * d[3] * x +
            2.0 * d[8] * x + 4.0 * d[9] * r2 * x;
  j(0, 1) = 2.0 * x * y * rad.derivative + 2.0 * d[2] * x + 2.0 * d[3] * y + 2.0 * d[8] * y +
            4.0 * d[9] * r2 * y;
  j(1, 0) = 2.0 * x * y * rad.derivative + 2.0 * d[2] * x + 2.0 * d[3] * y + 2.0 * d[10] * x +
            4.0 * d[11] * r2 * x;
  j(1, 1) = rad.factor + 2.0 * y * y * rad.derivative + 6.0 * d[2] * y + 2.0 * d[3] * x +
            2.0 * d[10] * y + 4.0 * d[11] * r2 * y;
  return j;
}

bool CameraModel::InLensDomain(const Eigen::Vector2d& xn) const {
  return xn.allFinite() && xn.norm() < fold_radius_;
}

std::optional<Eigen::Vector2d> CameraModel::Undistort(const Eigen::Vector2d& xd) const {
  if (!xd.allFinite()) return std::nullopt;
  // Newton's method from a few starting points (the distorted point itself first). Each step is
  // damped so that it never leaves the one-to-one disc, where a solution is unique if it exists.
  const double limit = fold_radius_;
  const double starts[] = {1.0, 0.5, 0.9, 0.25};
  for (double scale : starts) {
    Eigen::Vector2d x = xd * scale;
    if (x.norm() >= limit) x *= 0.9 * limit / x.norm();
    for (int iteration = 0; iteration < 50; ++iteration) {
      const Eigen::Vector2d residual = Distort(x) - xd;
      if (residual.norm() < 1e-14) break;
      const Eigen::Matrix2d jacobian = DistortJacobian(x);
      const double det = jacobian.determinant();
      if (!(std::abs(det) > 1e-12)) break;
      Eigen::Vector2d step = jacobian.inverse() * residual;
      double t = 1.0;
      while ((x - t * step).norm() >= limit && t > 1e-6) t *= 0.5;
      x -= t * step;
    }
    if (InLensDomain(x) && (Distort(x) - xd).norm() < 1e-11) return x;
  }
  return std::nullopt;
}

Eigen::Vector2d CameraModel::NormalizedToPixelLinear(const Eigen::Vector2d& xd) const {
  const Eigen::Matrix3d& k = camera_matrix_;
  return {k(0, 0) * xd.x() + k(0, 1) * xd.y() + k(0, 2), k(1, 1) * xd.y() + k(1, 2)};
}

Eigen::Vector2d CameraModel::PixelToNormalizedLinear(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector3d h = inverse_camera_matrix_ * pixel.homogeneous();
  return h.head<2>() / h.z();
}

Eigen::Vector2d CameraModel::NormalizedToPixel(const Eigen::Vector2d& xn) const {
  return NormalizedToPixelLinear(Distort(xn));
}

std::optional<Eigen::Vector2d> CameraModel::PixelToNormalized(const Eigen::Vector2d& pixel) const {
  return Undistort(PixelToNormalizedLinear(pixel));
}

std::optional<Eigen::Vector3d> CameraModel::PixelToRay(const Eigen::Vector2d& pixel) const {
  auto xn = PixelToNormalized(pixel);
  if (!xn) return std::nullopt;
  return xn->homogeneous().normalized();
}

bool CameraModel::InImage(const Eigen::Vector2d& pixel, double margin_px) const {
  return pixel.allFinite() && pixel.x() >= -0.5 + margin_px && pixel.y() >= -0.5 + margin_px &&
         pixel.x() <= width_ - 0.5 - margin_px && pixel.y() <= height_ - 0.5 - margin_px;
}

std::optional<Eigen::Vector2d> CameraModel::ProjectNormalized(const Eigen::Vector2d& xn,
                                                              double margin_px) const {
  if (!InLensDomain(xn)) return std::nullopt;
  const Eigen::Vector2d pixel = NormalizedToPixel(xn);
  if (!InImage(pixel, margin_px)) return std::nullopt;
  return pixel;
}

std::optional<Eigen::Vector2d> CameraModel::Project(const Eigen::Vector3d& point_camera,
                                                    double margin_px) const {
  if (!point_camera.allFinite() || !(point_camera.z() > 1e-9)) return std::nullopt;
  return ProjectNormalized(point_camera.head<2>() / point_camera.z(), margin_px);
}

}  // namespace nir
