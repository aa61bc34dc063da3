// The paper's detector: its pieces against hand-derived values and OpenCV, and the whole detector on
// exactly rendered spheres.
#include "Detection/paper_marker_detector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "Testing/test_marker_image.h"
#include "Geometry/stereo_rig.h"
#include "Testing/random_draws.h"

namespace nir {
namespace {

TEST(ConicCentre, IsEquationSevenAndEight) {
  // (x - 3)^2 + 2 (y + 1)^2 - 4 = 0: a = 1, b = 0, c = 2, d = -6, e = 4, f = 7.
  Eigen::Matrix<double, 6, 1> conic;
  conic << 1, 0, 2, -6, 4, 7;
  EXPECT_NEAR(ConicCentre(conic).x(), 3.0, 1e-12);
  EXPECT_NEAR(ConicCentre(conic).y(), -1.0, 1e-12);
}

TEST(FitEllipseDirect, RecoversAnExactEllipse) {
  std::vector<Eigen::Vector2d> points;
  const double cx = 612.3, cy = 401.7, a = 9.0, b = 6.0, angle = 0.5;
  for (int i = 0; i < 40; ++i) {
    const double t = 2.0 * M_PI * i / 40.0;
    const double x = a * std::cos(t), y = b * std::sin(t);
    points.emplace_back(cx + std::cos(angle) * x - std::sin(angle) * y,
                        cy + std::sin(angle) * x + std::cos(angle) * y);
  }
  const auto conic = FitEllipseDirect(points);
  ASSERT_TRUE(conic.has_value());
  const Eigen::Vector2d centre = ConicCentre(*conic);
  EXPECT_NEAR(centre.x(), cx, 1e-8);
  EXPECT_NEAR(centre.y(), cy, 1e-8);
  for (const auto& p : points) {
    const double value = (*conic)(0) * p.x() * p.x() + (*conic)(1) * p.x() * p.y() +
                         (*conic)(2) * p.y() * p.y() + (*conic)(3) * p.x() + (*conic)(4) * p.y() + (*conic)(5);
    const double gradient = std::hypot(2 * (*conic)(0) * p.x() + (*conic)(1) * p.y() + (*conic)(3),
                                       (*conic)(1) * p.x() + 2 * (*conic)(2) * p.y() + (*conic)(4));
    EXPECT_LT(std::abs(value) / gradient, 1e-8);  // algebraic distance over gradient: geometric
  }
}

TEST(FitEllipseDirect, AgreesWithOpenCVOnNoisyEdgePoints) {
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<Eigen::Vector2d> points;
  std::vector<cv::Point2f> cv_points;
  for (int i = 0; i < 60; ++i) {
    const double t = 2.0 * M_PI * i / 60.0;
    const Eigen::Vector2d n = testing::DrawVector2(noise, rng);
    points.emplace_back(200.0 + 8.0 * std::cos(t) + n.x(), 300.0 + 7.0 * std::sin(t) + n.y());
    cv_points.emplace_back(static_cast<float>(points.back().x()), static_cast<float>(points.back().y()));
  }
  const auto conic = FitEllipseDirect(points);
  ASSERT_TRUE(conic.has_value());
  const cv::RotatedRect reference = cv::fitEllipseDirect(cv_points);
  EXPECT_NEAR(ConicCentre(*conic).x(), reference.center.x, 2e-3);
  EXPECT_NEAR(ConicCentre(*conic).y(), reference.center.y, 2e-3);
  EXPECT_FALSE(FitEllipseDirect({{0, 0}, {1, 1}, {2, 2}}).has_value());
}

TEST(CircularityRmse, MatchesHandDerivedValues) {
  std::vector<Eigen::Vector2d> circle;
  for (int i = 0; i < 36; ++i) circle.emplace_back(5 * std::cos(i * M_PI / 18), 5 * std::sin(i * M_PI / 18));
  EXPECT_NEAR(CircularityRmse(circle), 0.0, 1e-12);
  // Square: 4 corners at sqrt(2), 4 edge midpoints at 1: (sqrt(2) - 1) / (sqrt(2) + 1).
  const std::vector<Eigen::Vector2d> square = {{1, 1}, {1, 0}, {1, -1}, {0, -1}, {-1, -1}, {-1, 0}, {-1, 1}, {0, 1}};
  EXPECT_NEAR(CircularityRmse(square), (std::sqrt(2.0) - 1.0) / (std::sqrt(2.0) + 1.0), 1e-12);
}

TEST(PaperMarkerDetector, FindsRenderedSpheresAndRejectsAGlint) {
  const StereoRig rig = PaperRig();
  const CameraModel& camera = rig.left;
  cv::Mat canvas = cv::Mat::zeros(camera.height(), camera.width(), CV_32F);
  std::vector<Eigen::Vector2d> truth;
  for (double depth : {1200.0, 1600.0, 2000.0}) {
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector2d pixel(200.0 + 250.0 * i + 0.3 * i, 200.0 + (depth - 1200.0) * 0.6 + 0.17 * i);
      const Eigen::Vector3d centre = testing::PointBehindPixel(camera, pixel, depth).value();
      testing::AddSphere(canvas, camera, centre, 5.75, 200.0, 4);
      truth.push_back(camera.NormalizedToPixel(centre.head<2>() / centre.z()));
    }
  }
  testing::AddGlint(canvas, {640, 900}, 15, 2.0, 0.3, 200.0);
  std::mt19937 rng(2);
  const cv::Mat image = testing::FinishImage(canvas, testing::TestImageStyle{}, rng);
  const PaperMarkerDetector detector;
  const ViewDetections detections = detector.Detect(image, camera);
  EXPECT_EQ(detections.markers.size(), truth.size());
  for (const auto& t : truth) {
    double best = 1e9;
    for (const auto& m : detections.markers) best = std::min(best, (m.pixel - t).norm());
    EXPECT_LT(best, 0.3);
  }
  bool glint_rejected = false;
  for (const auto& r : detections.rejected)
    if ((r.pixel - Eigen::Vector2d(640, 900)).norm() < 5 && r.reason == RejectReason::kNotRound) glint_rejected = true;
  EXPECT_TRUE(glint_rejected);
  // 16-bit input is accepted; sizes are checked.
  cv::Mat image16;
  image.convertTo(image16, CV_16U, 257.0);
  EXPECT_EQ(detector.Detect(image16, camera).markers.size(), detections.markers.size());
  EXPECT_THROW(detector.Detect(cv::Mat::zeros(100, 100, CV_8UC1), camera), std::invalid_argument);
}

}  // namespace
}  // namespace nir
