// Overlay drawing for `nirtrack detect --overlay` (see detection_overlay.h). Centres are drawn with
// cv::drawMarker at sub-pixel precision (shift = 4 fractional bits).
#include "Detection/detection_overlay.h"

#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace nir {

cv::Mat DrawDetectionOverlay(const cv::Mat& image, const ViewDetections& detections) {
  if (image.type() != CV_8UC1 && image.type() != CV_16UC1) {
    throw std::invalid_argument("overlay: image type " + cv::typeToString(image.type()) +
                                " is not supported (need CV_8UC1 or CV_16UC1)");
  }
  cv::Mat grey;
  if (image.depth() == CV_16U) {
    image.convertTo(grey, CV_8U, 255.0 / 65535.0);
  } else {
    grey = image;
  }
  cv::Mat overlay;
  cv::cvtColor(grey, overlay, cv::COLOR_GRAY2BGR);
  const cv::Scalar green(0, 220, 0), red(0, 0, 255), orange(0, 140, 255), grey_colour(160, 160, 160);
  for (const RejectedRegion& r : detections.rejected) {
    cv::Scalar colour = grey_colour;
    if (r.reason == RejectReason::kNotRound) colour = orange;
    if (r.reason == RejectReason::kTooSmall || r.reason == RejectReason::kTooLarge ||
        r.reason == RejectReason::kTouchesBorder || r.reason == RejectReason::kMerged)
      colour = red;
    const cv::Rect box(r.bounding_box.x - 2, r.bounding_box.y - 2, r.bounding_box.width + 4,
                       r.bounding_box.height + 4);
    cv::rectangle(overlay, box, colour, 1);
    cv::putText(overlay, ToString(r.reason), cv::Point(box.x, std::max(10, box.y - 3)),
                cv::FONT_HERSHEY_SIMPLEX, 0.35, colour, 1, cv::LINE_AA);
  }
  for (std::size_t i = 0; i < detections.markers.size(); ++i) {
    const MarkerObservation& m = detections.markers[i];
    const cv::Point centre(static_cast<int>(std::lround(m.pixel.x() * 16)),
                           static_cast<int>(std::lround(m.pixel.y() * 16)));
    const int radius = static_cast<int>(std::ceil(std::sqrt(m.area_px / M_PI))) + 4;
    cv::circle(overlay, centre, radius * 16, green, 1, cv::LINE_AA, 4);
    cv::line(overlay, centre - cv::Point(4 * 16, 0), centre + cv::Point(4 * 16, 0), green, 1, cv::LINE_AA, 4);
    cv::line(overlay, centre - cv::Point(0, 4 * 16), centre + cv::Point(0, 4 * 16), green, 1, cv::LINE_AA, 4);
    cv::putText(overlay, std::to_string(i) + (m.saturated ? " sat" : ""),
                cv::Point(static_cast<int>(m.pixel.x()) + radius + 2, static_cast<int>(m.pixel.y()) + 4),
                cv::FONT_HERSHEY_SIMPLEX, 0.35, green, 1, cv::LINE_AA);
  }
  return overlay;
}

}  // namespace nir
