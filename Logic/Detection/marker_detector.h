// One interface for the marker detectors: the paper's (sec. 2.3) and the default.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "Detection/marker_observation.h"
#include "Geometry/camera_model.h"

namespace nir {

class MarkerDetector {
 public:
  virtual ~MarkerDetector() = default;
  // image: CV_8UC1 or CV_16UC1 of the camera's size. Throws std::invalid_argument naming both sizes
  // (or the type) otherwise. Must be safe to call from several threads on different images.
  virtual ViewDetections Detect(const cv::Mat& image, const CameraModel& camera) const = 0;
  virtual std::string name() const = 0;
};

// "default" or "paper"; throws std::invalid_argument otherwise.
std::unique_ptr<MarkerDetector> MakeMarkerDetector(const std::string& name);

}  // namespace nir
