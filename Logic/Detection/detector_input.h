// Checks shared by every detector: the image must be mono 8- or 16-bit and of the camera's size.
#pragma once

#include <opencv2/core.hpp>

#include "Geometry/camera_model.h"

namespace nir {

// Throws std::invalid_argument naming the image's and the camera's sizes, or the unsupported type.
void CheckDetectorInput(const cv::Mat& image, const CameraModel& camera);

// Largest grey level of the image's type: 255 or 65535.
double MaxGreyLevel(const cv::Mat& image);

}  // namespace nir
