// A picture of what a detector did in one view, for people: accepted centres as green crosses in
// circles (with their index), rejected regions as labelled boxes (orange: shape, red: size/border/
// merged, grey: other).
#pragma once

#include <opencv2/core.hpp>

#include "Detection/marker_observation.h"

namespace nir {

// BGR 8-bit image of the same size as `image` (CV_8UC1 or CV_16UC1, 16-bit scaled to 8 bits).
cv::Mat DrawDetectionOverlay(const cv::Mat& image, const ViewDetections& detections);

}  // namespace nir
