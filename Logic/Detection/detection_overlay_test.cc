// The overlay marks accepted centres in green and rejected regions in their colour, on a copy.
#include "Detection/detection_overlay.h"

#include <gtest/gtest.h>

namespace nir {
namespace {

TEST(DetectionOverlay, DrawsAcceptedAndRejectedInTheirColours) {
  cv::Mat image(200, 300, CV_16UC1, cv::Scalar(1000));
  ViewDetections detections;
  MarkerObservation m;
  m.pixel = Eigen::Vector2d(50.25, 60.5);
  m.area_px = 80;
  detections.markers.push_back(m);
  RejectedRegion r;
  r.bounding_box = cv::Rect(200, 100, 20, 6);
  r.pixel = Eigen::Vector2d(210, 103);
  r.reason = RejectReason::kMerged;
  detections.rejected.push_back(r);
  const cv::Mat overlay = DrawDetectionOverlay(image, detections);
  ASSERT_EQ(overlay.type(), CV_8UC3);
  ASSERT_EQ(overlay.size(), image.size());
  const cv::Vec3b at_centre = overlay.at<cv::Vec3b>(60, 50);  // the cross
  EXPECT_GT(at_centre[1], at_centre[2]);
  const cv::Vec3b on_box = overlay.at<cv::Vec3b>(98, 210);     // top edge of the box (2 px margin)
  EXPECT_GT(on_box[2], 200);
  EXPECT_LT(on_box[1], 50);
  const cv::Vec3b elsewhere = overlay.at<cv::Vec3b>(150, 100);
  EXPECT_EQ(elsewhere[0], elsewhere[2]);  // untouched grey
  EXPECT_EQ(image.at<std::uint16_t>(60, 50), 1000);  // input unchanged
  EXPECT_THROW(DrawDetectionOverlay(cv::Mat(10, 10, CV_32F), detections), std::invalid_argument);
}

}  // namespace
}  // namespace nir
