// Pinhole camera with skew and the Brown-Conrady lens distortion of the paper's eq. (1)-(3), which is
// OpenCV's model (k1 k2 p1 p2 k3 [k4 k5 k6 [s1 s2 s3 s4]]): Bradski & Kaehler, "Learning OpenCV",
// ch. 11; OpenCV calib3d "Camera Calibration and 3D Reconstruction".
//
// Coordinates used throughout:
//   pixel       (u, v): distorted image coordinates, pixel centres at integers (OpenCV convention).
//   normalized  (x, y): undistorted, x = X/Z, y = Y/Z in the camera frame.
//   distorted normalized: normalized coordinates after the lens polynomial, before K.
//
// Strong distortion (the paper's right camera has k3 = -10.3) makes the radial polynomial fold back:
// points far outside the field of view land inside the image. The model computes the radius up to
// which the lens map is one-to-one and treats everything beyond it as not visible.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

namespace nir {

class CameraModel {
 public:
  CameraModel() = default;
  // camera_matrix: [[fx, skew, cx], [0, fy, cy], [0, 0, 1]]. distortion: 0, 4, 5, 8 or 12
  // OpenCV coefficients. Throws std::invalid_argument on non-finite or non-positive focal lengths.
  CameraModel(const Eigen::Matrix3d& camera_matrix, std::vector<double> distortion, int width,
              int height);

  const Eigen::Matrix3d& camera_matrix() const { return camera_matrix_; }
  const std::vector<double>& distortion() const { return distortion_; }
  int width() const { return width_; }
  int height() const { return height_; }
  double fx() const { return camera_matrix_(0, 0); }
  double fy() const { return camera_matrix_(1, 1); }
  // Mean focal length in pixels: converts normalized distances into pixels.
  double focal_px() const { return 0.5 * (fx() + fy()); }

  // Lens polynomial: normalized -> distorted normalized. No validity check.
  Eigen::Vector2d Distort(const Eigen::Vector2d& normalized) const;
  // Jacobian of Distort at `normalized`.
  Eigen::Matrix2d DistortJacobian(const Eigen::Vector2d& normalized) const;
  // Distorted normalized -> normalized by Newton's method, within the one-to-one region.
  // nullopt when no preimage exists there (e.g. image corners beyond the lens's fold radius).
  std::optional<Eigen::Vector2d> Undistort(const Eigen::Vector2d& distorted_normalized) const;

  // K applied to (distorted) normalized coordinates, and its inverse.
  Eigen::Vector2d NormalizedToPixelLinear(const Eigen::Vector2d& distorted_normalized) const;
  Eigen::Vector2d PixelToNormalizedLinear(const Eigen::Vector2d& pixel) const;

  // Normalized -> pixel through the lens. No validity check: use ProjectNormalized for that.
  Eigen::Vector2d NormalizedToPixel(const Eigen::Vector2d& normalized) const;
  // Pixel -> normalized (undistorted); nullopt where the pixel has no preimage in the valid region.
  std::optional<Eigen::Vector2d> PixelToNormalized(const Eigen::Vector2d& pixel) const;
  // Pixel -> unit ray direction in the camera frame.
  std::optional<Eigen::Vector3d> PixelToRay(const Eigen::Vector2d& pixel) const;

  // True where the lens map is one-to-one (radius below the fold radius).
  bool InLensDomain(const Eigen::Vector2d& normalized) const;
  // Normalized -> pixel only if the point is in the lens domain and lands inside the image
  // (margin_px inside the border; negative margins allow points just outside).
  std::optional<Eigen::Vector2d> ProjectNormalized(const Eigen::Vector2d& normalized,
                                                   double margin_px = 0.0) const;
  // Camera-frame point -> pixel; nullopt if behind the camera, folded, or outside the image.
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& point_camera,
                                         double margin_px = 0.0) const;
  bool InImage(const Eigen::Vector2d& pixel, double margin_px = 0.0) const;

  // Radius (in normalized units) below which the lens map is one-to-one. +inf when it never folds.
  double fold_radius() const { return fold_radius_; }

 private:
  void ComputeFoldRadius();

  Eigen::Matrix3d camera_matrix_ = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d inverse_camera_matrix_ = Eigen::Matrix3d::Identity();
  std::vector<double> distortion_ = std::vector<double>(12, 0.0);  // always padded to 12
  std::vector<double> distortion_as_given_;
  int width_ = 0;
  int height_ = 0;
  double fold_radius_ = 0.0;
};

}  // namespace nir
