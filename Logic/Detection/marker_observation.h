// What a detector reports for one view: accepted marker centres and the regions it rejected, why.
#pragma once

#include <Eigen/Core>
#include <opencv2/core/types.hpp>
#include <string>
#include <vector>

namespace nir {

struct MarkerObservation {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();       // distorted, pixel centres at integers
  Eigen::Vector2d normalized = Eigen::Vector2d::Zero();  // undistorted normalized coordinates
  double area_px = 0.0;
  double circularity = 0.0;   // 1 for a perfect disc
  double peak = 0.0;          // brightest pixel, in the image's grey levels
  bool saturated = false;
  double sigma_px = 0.0;      // 1-sigma uncertainty estimate of the centre, pixels
};

enum class RejectReason {
  kTooSmall,
  kTooLarge,
  kNotRound,       // glint: elongated or irregular
  kTouchesBorder,
  kMerged,         // two spheres merged into one blob
  kNotInLensDomain,
  kOther,
};
const char* ToString(RejectReason reason);

struct RejectedRegion {
  cv::Rect bounding_box;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  RejectReason reason = RejectReason::kOther;
};

struct ViewDetections {
  std::vector<MarkerObservation> markers;
  std::vector<RejectedRegion> rejected;
};

}  // namespace nir
