// Input checks shared by the detectors (see detector_input.h).
#include "Detection/detector_input.h"

#include <stdexcept>
#include <string>

namespace nir {

void CheckDetectorInput(const cv::Mat& image, const CameraModel& camera) {
  if (image.empty()) throw std::invalid_argument("marker detection: the image is empty");
  if (image.type() != CV_8UC1 && image.type() != CV_16UC1) {
    throw std::invalid_argument("marker detection: image type " + cv::typeToString(image.type()) +
                                " is not supported (need CV_8UC1 or CV_16UC1 mono)");
  }
  if (image.cols != camera.width() || image.rows != camera.height()) {
    throw std::invalid_argument("marker detection: image is " + std::to_string(image.cols) + "x" +
                                std::to_string(image.rows) + " but the camera is " +
                                std::to_string(camera.width()) + "x" +
                                std::to_string(camera.height()));
  }
}

double MaxGreyLevel(const cv::Mat& image) { return image.depth() == CV_16U ? 65535.0 : 255.0; }

}  // namespace nir
