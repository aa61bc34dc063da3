// The paper's marker detector (Wang, Zhong & Zhu 2022, sec. 2.3, eq. 4-8); see the header.
// Ellipse fit: Fitzgibbon, Pilu & Fisher, "Direct least square fitting of ellipses", IEEE PAMI 21(5),
// 1999, solved as in Halir & Flusser, "Numerically stable direct least squares fitting of ellipses",
// WSCG 1998.
#include "Detection/paper_marker_detector.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "Detection/detector_input.h"

namespace nir {

double CircularityRmse(const std::vector<Eigen::Vector2d>& points) {
  if (points.empty()) return 1.0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& p : points) centroid += p;
  centroid /= static_cast<double>(points.size());
  std::vector<double> distances;
  distances.reserve(points.size());
  double mean = 0.0;
  for (const auto& p : points) {
    distances.push_back((p - centroid).norm());
    mean += distances.back();
  }
  mean /= static_cast<double>(points.size());
  if (mean <= 0.0) return 1.0;
  double sum = 0.0;
  for (double d : distances) sum += std::pow((d - mean) / mean, 2);
  return std::sqrt(sum / static_cast<double>(points.size()));
}

std::optional<Eigen::Matrix<double, 6, 1>> FitEllipseDirect(const std::vector<Eigen::Vector2d>& points) {
  const int n = static_cast<int>(points.size());
  if (n < 6) return std::nullopt;
  // Centre and scale so that the design matrix is well conditioned.
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += p;
  mean /= n;
  double scale = 0.0;
  for (const auto& p : points) scale += (p - mean).norm();
  scale /= n;
  if (scale <= 0.0) return std::nullopt;
  Eigen::MatrixXd d1(n, 3), d2(n, 3);
  for (int i = 0; i < n; ++i) {
    const double x = (points[i].x() - mean.x()) / scale, y = (points[i].y() - mean.y()) / scale;
    d1.row(i) << x * x, x * y, y * y;
    d2.row(i) << x, y, 1.0;
  }
  const Eigen::Matrix3d s1 = d1.transpose() * d1;
  const Eigen::Matrix3d s2 = d1.transpose() * d2;
  const Eigen::Matrix3d s3 = d2.transpose() * d2;
  Eigen::FullPivLU<Eigen::Matrix3d> s3_lu(s3);
  if (!s3_lu.isInvertible()) return std::nullopt;
  const Eigen::Matrix3d t = -s3_lu.solve(s2.transpose());
  const Eigen::Matrix3d m = s1 + s2 * t;
  // Premultiply by the inverse of the constraint matrix C1 = [[0,0,2],[0,-1,0],[2,0,0]].
  Eigen::Matrix3d reduced;
  reduced.row(0) = m.row(2) / 2.0;
  reduced.row(1) = -m.row(1);
  reduced.row(2) = m.row(0) / 2.0;
  Eigen::EigenSolver<Eigen::Matrix3d> eigen(reduced);
  int best = -1;
  double best_condition = 0.0;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d v = eigen.eigenvectors().col(k).real();
    const double condition = 4.0 * v(0) * v(2) - v(1) * v(1);
    if (condition > best_condition) {
      best_condition = condition;
      best = k;
    }
  }
  if (best < 0) return std::nullopt;
  const Eigen::Vector3d a1 = eigen.eigenvectors().col(best).real();
  const Eigen::Vector3d a2 = t * a1;
  // Back to the original coordinates: x_s = (x - mx) / s.
  const double a = a1(0), b = a1(1), c = a1(2), d = a2(0), e = a2(1), f = a2(2);
  const double mx = mean.x(), my = mean.y(), s = scale;
  Eigen::Matrix<double, 6, 1> conic;
  const double A = a / (s * s), B = b / (s * s), C = c / (s * s), D = d / s, E = e / s;
  conic(0) = A;
  conic(1) = B;
  conic(2) = C;
  conic(3) = D - 2.0 * A * mx - B * my;
  conic(4) = E - 2.0 * C * my - B * mx;
  conic(5) = A * mx * mx + B * mx * my + C * my * my - D * mx - E * my + f;
  if (!conic.allFinite()) return std::nullopt;
  return conic;
}

Eigen::Vector2d ConicCentre(const Eigen::Matrix<double, 6, 1>& m) {
  const double a = m(0), b = m(1), c = m(2), d = m(3), e = m(4);
  const double denominator = b * b - 4.0 * a * c;
  return Eigen::Vector2d((2.0 * c * d - b * e) / denominator, (2.0 * a * e - b * d) / denominator);
}

PaperMarkerDetector::PaperMarkerDetector(PaperDetectorOptions options) : options_(options) {}

ViewDetections PaperMarkerDetector::Detect(const cv::Mat& image, const CameraModel& camera) const {
  CheckDetectorInput(image, camera);
  const double full_scale = MaxGreyLevel(image);
  cv::Mat image8;
  if (image.depth() == CV_16U) {
    image.convertTo(image8, CV_8U, 255.0 / 65535.0);  // Canny needs 8 bits; the paper's camera gives 8
  } else {
    image8 = image;
  }
  cv::Mat edges;
  cv::Canny(image8, edges, options_.canny_low, options_.canny_high, options_.canny_aperture);
  std::vector<std::vector<cv::Point>> contours;
  // Outer contours only: a closed 1-pixel edge ring would otherwise give its hole as a second contour.
  cv::findContours(edges, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);

  ViewDetections result;
  for (const auto& contour : contours) {
    if (static_cast<int>(contour.size()) < options_.min_contour_points) continue;
    const cv::Rect box = cv::boundingRect(contour);
    Eigen::Vector2d box_centre(box.x + 0.5 * (box.width - 1), box.y + 0.5 * (box.height - 1));
    auto reject = [&](RejectReason reason, const Eigen::Vector2d& pixel) {
      RejectedRegion r;
      r.bounding_box = box;
      r.pixel = pixel;
      r.reason = reason;
      result.rejected.push_back(r);
    };
    // Undistort the contour pixels, back to pixel units through K (no distortion).
    std::vector<Eigen::Vector2d> undistorted;
    undistorted.reserve(contour.size());
    bool in_domain = true;
    for (const cv::Point& p : contour) {
      const auto normalized = camera.PixelToNormalized(Eigen::Vector2d(p.x, p.y));
      if (!normalized) {
        in_domain = false;
        break;
      }
      undistorted.push_back(camera.NormalizedToPixelLinear(*normalized));
    }
    if (!in_domain) {
      reject(RejectReason::kNotInLensDomain, box_centre);
      continue;
    }
    const double rmse = CircularityRmse(undistorted);
    if (rmse >= options_.max_circularity_rmse) {
      reject(RejectReason::kNotRound, box_centre);
      continue;
    }
    double area = 0.0;  // shoelace formula on the undistorted contour
    for (std::size_t i = 0; i < undistorted.size(); ++i) {
      const Eigen::Vector2d& p = undistorted[i];
      const Eigen::Vector2d& q = undistorted[(i + 1) % undistorted.size()];
      area += p.x() * q.y() - q.x() * p.y();
    }
    area = 0.5 * std::abs(area);
    const double count = options_.size_measure == PaperSizeMeasure::kEnclosedArea
                             ? area
                             : static_cast<double>(undistorted.size());
    if (count < options_.min_pixels) {
      reject(RejectReason::kTooSmall, box_centre);
      continue;
    }
    if (count > options_.max_pixels) {
      reject(RejectReason::kTooLarge, box_centre);
      continue;
    }
    const auto conic = FitEllipseDirect(undistorted);
    if (!conic) {
      reject(RejectReason::kOther, box_centre);
      continue;
    }
    const Eigen::Vector2d centre_undistorted_px = ConicCentre(*conic);
    const Eigen::Vector2d normalized = camera.PixelToNormalizedLinear(centre_undistorted_px);
    if (!centre_undistorted_px.allFinite() || !camera.InLensDomain(normalized)) {
      reject(RejectReason::kNotInLensDomain, box_centre);
      continue;
    }
    MarkerObservation marker;
    marker.normalized = normalized;
    marker.pixel = camera.NormalizedToPixel(normalized);
    marker.area_px = area;
    marker.circularity = 1.0 - rmse;
    double peak = 0.0;
    cv::minMaxLoc(image(box), nullptr, &peak);
    marker.peak = peak;
    marker.saturated = peak >= options_.saturation_fraction * full_scale;
    // Radial scatter of the edge points over the square root of their number, per axis.
    const double mean_radius = std::sqrt(area / M_PI);
    marker.sigma_px = rmse * mean_radius * std::sqrt(2.0 / static_cast<double>(undistorted.size()));
    result.markers.push_back(marker);
  }
  return result;
}

}  // namespace nir
