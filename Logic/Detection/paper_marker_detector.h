// The marker detector of Wang, Zhong & Zhu 2022, sec. 2.3, with the paper's parameters as defaults:
// Canny edges; OpenCV contours; contour pixels undistorted (the image never is); circularity filter
// (normalised RMSE of the radii, eq. 4 with its bracket closed after the ratio, t_r = 0.224);
// pixel-count filter
// [60, 250]; Fitzgibbon direct least-squares ellipse fit; centre by eq. (7)-(8).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "Detection/marker_detector.h"

namespace nir {

// What the paper's "number of pixels of the contour" counts. The paper gives 250 at 1.2 m and 60 at
// 2 m. For its cameras (f = 1752 px) an 11.5 mm sphere is 16.8 px across at 1.2 m and 10.1 px at 2 m:
// the enclosed area (222 and 80 px) fits that range, the traced contour length (about 53 and 32) does
// not. kEnclosedArea is therefore the default; kContourPoints is the literal reading.
enum class PaperSizeMeasure { kEnclosedArea, kContourPoints };

struct PaperDetectorOptions {
  // Canny thresholds on the 8-bit image (the paper does not give them; OpenCV's usual 1:3 ratio).
  double canny_low = 50.0;
  double canny_high = 150.0;
  int canny_aperture = 3;
  double max_circularity_rmse = 0.224;  // t_r, Table 1
  double min_pixels = 60.0;             // sec. 2.3: 60 pixels at 2 m
  double max_pixels = 250.0;            // 250 pixels at 1.2 m
  PaperSizeMeasure size_measure = PaperSizeMeasure::kEnclosedArea;
  int min_contour_points = 6;  // fewer cannot define an ellipse; such specks are not reported
  double saturation_fraction = 0.995;
};

class PaperMarkerDetector : public MarkerDetector {
 public:
  explicit PaperMarkerDetector(PaperDetectorOptions options = {});
  ViewDetections Detect(const cv::Mat& image, const CameraModel& camera) const override;
  std::string name() const override { return "paper"; }
  const PaperDetectorOptions& options() const { return options_; }

 private:
  PaperDetectorOptions options_;
};

// Normalised RMSE of the distances of the points to their centroid (the paper's eq. 4, with the
// bracket closed after the ratio): sqrt(mean(((d_j - o) / o)^2)), o the mean distance.
double CircularityRmse(const std::vector<Eigen::Vector2d>& points);

// Conic a x^2 + b xy + c y^2 + d x + e y + f = 0 fitted by Fitzgibbon, Pilu & Fisher 1999 (direct
// least squares, constrained to 4ac - b^2 = 1), in the numerically stable form of Halir & Flusser
// 1998, on centred and scaled points. Coefficients are for the original coordinates.
// nullopt for fewer than 6 points or a degenerate fit.
std::optional<Eigen::Matrix<double, 6, 1>> FitEllipseDirect(const std::vector<Eigen::Vector2d>& points);

// Centre of a conic, eq. (7)-(8): xc = (2cd - be) / (b^2 - 4ac), yc = (2ae - bd) / (b^2 - 4ac).
Eigen::Vector2d ConicCentre(const Eigen::Matrix<double, 6, 1>& conic);

}  // namespace nir
