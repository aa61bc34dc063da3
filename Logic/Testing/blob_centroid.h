// A reference centre for rendered markers in tests, independent of the detectors: the intensity
// centroid (first image moments) of a square window around `pixel`, above the window's minimum plus
// `cut` grey levels (the background and its noise). For tests only.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace nir::testing {

inline Eigen::Vector2d WindowCentroid(const cv::Mat& image, const Eigen::Vector2d& pixel, int half, double cut) {
  const cv::Rect window = cv::Rect(static_cast<int>(pixel.x()) - half, static_cast<int>(pixel.y()) - half,
                                   2 * half + 1, 2 * half + 1) &
                          cv::Rect(0, 0, image.cols, image.rows);
  cv::Mat patch;
  image(window).convertTo(patch, CV_64F);
  double low = 0;
  cv::minMaxLoc(patch, &low);
  patch -= low + cut;
  cv::max(patch, 0.0, patch);
  const cv::Moments m = cv::moments(patch, false);
  return {window.x + m.m10 / m.m00, window.y + m.m01 / m.m00};
}

}  // namespace nir::testing
