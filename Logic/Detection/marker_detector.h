// One interface for the marker detectors: the paper's (sec. 2.3) and the default.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "Detection/marker_observation.h"
#include "Geometry/camera_model.h"

namespace nir {

class MarkerDetector {
 public:
  virtual ~MarkerDetector() = default;
  // image: CV_8UC1 or CV_16UC1 of the camera's size. Throws std::invalid_argument naming both sizes
  // (or the type) otherwise. Must be safe to call from several threads on different images.
  virtual ViewDetections Detect(const cv::Mat& image, const CameraModel& camera) const = 0;
  // The same detection seeded only inside `windows` (pixel rectangles, clipped to the image): every
  // region Detect would seed on a scanned row inside a window is grown and analysed whole, with the
  // same frame levels, so it is reported exactly as Detect reports it; regions elsewhere are not
  // looked at. The default detects the whole image.
  virtual ViewDetections DetectInWindows(const cv::Mat& image, const CameraModel& camera,
                                         const std::vector<cv::Rect>& windows) const {
    (void)windows;
    return Detect(image, camera);
  }
  virtual std::string name() const = 0;
};

// "default" or "paper"; throws std::invalid_argument otherwise.
std::unique_ptr<MarkerDetector> MakeMarkerDetector(const std::string& name);

}  // namespace nir
