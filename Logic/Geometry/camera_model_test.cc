// Camera model against OpenCV's projectPoints / undistortPoints on both cameras of the paper's rig.
#include "Geometry/camera_model.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "Geometry/stereo_rig.h"

namespace nir {
namespace {

std::vector<cv::Point2d> OpenCvProject(const CameraModel& camera, const std::vector<Eigen::Vector2d>& normalized) {
  std::vector<cv::Point3d> points;
  for (const auto& x : normalized) points.emplace_back(x.x(), x.y(), 1.0);
  cv::Mat k;
  cv::eigen2cv(Eigen::MatrixXd(camera.camera_matrix()), k);
  std::vector<double> d(camera.distortion().begin(), camera.distortion().begin() + 5);
  std::vector<cv::Point2d> pixels;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, d, pixels);
  return pixels;
}

// OpenCV's projectPoints and undistortPoints ignore the skew term K(0,1) (MATLAB's toolbox, which the
// paper used, estimates it). The comparisons with OpenCV use the paper's cameras without skew; skew is
// checked by hand below.
class PaperCameras : public ::testing::TestWithParam<int> {
 protected:
  CameraModel camera() const {
    const StereoRig rig = PaperRig();
    const CameraModel& cam = GetParam() == 0 ? rig.left : rig.right;
    Eigen::Matrix3d k = cam.camera_matrix();
    k(0, 1) = 0.0;
    return CameraModel(k, cam.distortion(), cam.width(), cam.height());
  }
};

TEST_P(PaperCameras, ProjectionMatchesOpenCvOverDenseGrid) {
  const CameraModel cam = camera();
  std::vector<Eigen::Vector2d> grid;
  for (double x = -0.45; x <= 0.45; x += 0.01)
    for (double y = -0.4; y <= 0.4; y += 0.01)
      if (cam.InLensDomain({x, y})) grid.emplace_back(x, y);
  ASSERT_GT(grid.size(), 3000u);
  const auto reference = OpenCvProject(cam, grid);
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const Eigen::Vector2d ours = cam.NormalizedToPixel(grid[i]);
    EXPECT_NEAR(ours.x(), reference[i].x, 1e-7);
    EXPECT_NEAR(ours.y(), reference[i].y, 1e-7);
  }
}

TEST_P(PaperCameras, UndistortionRoundTripsEveryPixelWithAPreimage) {
  const CameraModel cam = camera();
  int with_preimage = 0, without = 0;
  double worst_px = 0.0;
  for (double v = -0.5; v <= cam.height() - 0.5; v += 8.0) {
    for (double u = -0.5; u <= cam.width() - 0.5; u += 8.0) {
      const Eigen::Vector2d pixel(u, v);
      auto xn = cam.PixelToNormalized(pixel);
      if (!xn) {
        ++without;
        continue;
      }
      ++with_preimage;
      EXPECT_TRUE(cam.InLensDomain(*xn));
      worst_px = std::max(worst_px, (cam.NormalizedToPixel(*xn) - pixel).norm());
    }
  }
  EXPECT_LT(worst_px, 1e-6);
  // The left lens is mild: every pixel is reachable. The right lens folds (k3 = -10.3) before the
  // image corners, which no ray reaches.
  if (GetParam() == 0) EXPECT_EQ(without, 0);
  EXPECT_GT(with_preimage, 0.9 * (with_preimage + without));
  RecordProperty("pixels_without_preimage", without);
}

TEST_P(PaperCameras, UndistortionAgreesWithOpenCvIterativeUndistort) {
  const CameraModel cam = camera();
  cv::Mat k;
  cv::eigen2cv(Eigen::MatrixXd(cam.camera_matrix()), k);
  std::vector<double> d(cam.distortion().begin(), cam.distortion().begin() + 5);
  std::vector<cv::Point2d> pixels;
  for (double v = 100; v < 924; v += 37)
    for (double u = 100; u < 1180; u += 41) pixels.emplace_back(u, v);
  std::vector<cv::Point2d> reference;
  cv::undistortPoints(pixels, reference, k, d, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 500, 1e-15));
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    auto xn = cam.PixelToNormalized({pixels[i].x, pixels[i].y});
    ASSERT_TRUE(xn.has_value());
    EXPECT_NEAR(xn->x() * cam.fx(), reference[i].x * cam.fx(), 1e-6);
    EXPECT_NEAR(xn->y() * cam.fy(), reference[i].y * cam.fy(), 1e-6);
  }
}

INSTANTIATE_TEST_SUITE_P(LeftAndRight, PaperCameras, ::testing::Values(0, 1));

TEST(CameraModel, SkewShearsThePixelGrid) {
  const CameraModel left = PaperRig().left;
  const Eigen::Vector2d xn(0.1, -0.2);
  const Eigen::Vector2d xd = left.Distort(xn);
  const Eigen::Vector2d pixel = left.NormalizedToPixel(xn);
  EXPECT_NEAR(pixel.x(), 1751.783 * xd.x() + 0.3731 * xd.y() + 641.047, 1e-9);
  EXPECT_NEAR(pixel.y(), 1749.971 * xd.y() + 495.806, 1e-9);
  auto back = left.PixelToNormalized(pixel);
  ASSERT_TRUE(back.has_value());
  EXPECT_LT((*back - xn).norm(), 1e-12);
}

TEST(CameraModel, PointsBeyondTheFoldAreNotProjectedIntoTheImage) {
  const CameraModel right = PaperRig().right;
  ASSERT_TRUE(std::isfinite(right.fold_radius()));
  // 35 degrees off axis: far outside the ~20 degree field of view, but the polynomial folds it back
  // near the image centre.
  const Eigen::Vector2d outside(0.7, 0.0);
  const Eigen::Vector2d folded = right.NormalizedToPixel(outside);
  ASSERT_TRUE(right.InImage(folded)) << "the fold should land inside the image: " << folded.transpose();
  EXPECT_FALSE(right.ProjectNormalized(outside).has_value());
  EXPECT_FALSE(right.Project(Eigen::Vector3d(700, 0, 1000)).has_value());
  // Undistorting the folded pixel gives the true in-view ray, not the folded one.
  auto back = right.PixelToNormalized(folded);
  ASSERT_TRUE(back.has_value());
  EXPECT_LT(back->norm(), right.fold_radius());
  EXPECT_GT((*back - outside).norm(), 0.1);
}

TEST(CameraModel, ProjectRejectsPointsBehindTheCameraAndOutsideTheImage) {
  const CameraModel left = PaperRig().left;
  EXPECT_FALSE(left.Project({0, 0, -1000}).has_value());
  EXPECT_FALSE(left.Project({0, 0, 0}).has_value());
  EXPECT_FALSE(left.Project({2000, 0, 1000}).has_value());
  EXPECT_FALSE(left.Project({std::nan(""), 0, 1000}).has_value());
  auto centre = left.Project({0, 0, 1500});
  ASSERT_TRUE(centre.has_value());
  EXPECT_NEAR(centre->x(), 641.047, 1e-9);
  EXPECT_NEAR(centre->y(), 495.806, 1e-9);
}

TEST(CameraModel, PixelToRayIsTheUnitDirectionOfTheProjectedPoint) {
  const CameraModel right = PaperRig().right;
  const Eigen::Vector3d point(-120.0, 80.0, 1400.0);
  auto pixel = right.Project(point);
  ASSERT_TRUE(pixel.has_value());
  auto ray = right.PixelToRay(*pixel);
  ASSERT_TRUE(ray.has_value());
  EXPECT_NEAR(ray->norm(), 1.0, 1e-12);
  EXPECT_LT((*ray - point.normalized()).norm(), 1e-10);
}

TEST(CameraModel, RejectsInvalidParameters) {
  Eigen::Matrix3d k;
  k << 1000, 0, 320, 0, 1000, 240, 0, 0, 1;
  EXPECT_NO_THROW(CameraModel(k, {}, 640, 480));
  Eigen::Matrix3d negative = k;
  negative(0, 0) = -5;
  EXPECT_THROW(CameraModel(negative, {}, 640, 480), std::invalid_argument);
  Eigen::Matrix3d nan = k;
  nan(1, 2) = std::nan("");
  EXPECT_THROW(CameraModel(nan, {}, 640, 480), std::invalid_argument);
  EXPECT_THROW(CameraModel(k, {0.1, 0.2, 0.3}, 640, 480), std::invalid_argument);
  EXPECT_THROW(CameraModel(k, {0.1, std::nan(""), 0, 0, 0}, 640, 480), std::invalid_argument);
  EXPECT_THROW(CameraModel(k, {}, 0, 480), std::invalid_argument);
}

TEST(CameraModel, RationalAndThinPrismModelsMatchOpenCv) {
  Eigen::Matrix3d k;
  k << 1500, 0.0, 640, 0, 1490, 500, 0, 0, 1;
  const std::vector<double> d = {-0.2, 0.05, 1e-3, -5e-4, 0.01, 0.1, 0.02, 0.001, 1e-3, -2e-4, 5e-4, 1e-4};
  const CameraModel cam(k, d, 1280, 1024);
  std::vector<cv::Point3d> points;
  std::vector<Eigen::Vector2d> normalized;
  for (double x = -0.4; x <= 0.4; x += 0.05)
    for (double y = -0.3; y <= 0.3; y += 0.05) points.emplace_back(x, y, 1.0), normalized.emplace_back(x, y);
  cv::Mat kcv;
  cv::eigen2cv(Eigen::MatrixXd(k), kcv);
  std::vector<cv::Point2d> reference;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), kcv, d, reference);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d ours = cam.NormalizedToPixel(normalized[i]);
    EXPECT_NEAR(ours.x(), reference[i].x, 1e-7);
    EXPECT_NEAR(ours.y(), reference[i].y, 1e-7);
    auto back = cam.PixelToNormalized(ours);
    ASSERT_TRUE(back.has_value());
    EXPECT_LT((*back - normalized[i]).norm() * 1500, 1e-6);
  }
}

}  // namespace
}  // namespace nir
