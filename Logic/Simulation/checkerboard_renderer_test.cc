// Checkerboard renderer against independent truth: the corners OpenCV finds in a rendered image must
// sit where CameraModel::Project puts the board's corners (forward projection, while the renderer
// casts rays backwards through the lens); edge pixels integrate area coverage.
#include "Simulation/checkerboard_renderer.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "Geometry/stereo_rig.h"

namespace nir {
namespace {

CameraModel PinholeCamera() {
  Eigen::Matrix3d k;
  k << 1000, 0, 320, 0, 1000, 240, 0, 0, 1;
  return CameraModel(k, {}, 640, 480);
}

cv::Mat ToEightBit(const cv::Mat& electrons, double white) {
  cv::Mat image;
  electrons.convertTo(image, CV_8U, 220.0 / white, 15.0);
  return image;
}

TEST(Checkerboard, GeometryAndShading) {
  Checkerboard board{9, 6, 40.0, 20.0};
  const auto corners = board.InnerCorners();
  ASSERT_EQ(corners.size(), 54u);
  EXPECT_TRUE(corners[10].isApprox(Eigen::Vector3d(40, 40, 0)));  // row 1, column 1
  EXPECT_EQ(board.ShadeAt(-20, -20), 0);     // square (0, 0) black
  EXPECT_EQ(board.ShadeAt(20, -20), 1);
  EXPECT_EQ(board.ShadeAt(20, 20), 0);
  EXPECT_EQ(board.ShadeAt(-50, 0), 1);       // border
  EXPECT_EQ(board.ShadeAt(-70, 0), -1);      // off the board
  EXPECT_EQ(board.ShadeAt(9 * 40 + 10, 0), 1);
}

TEST(CheckerboardRenderer, EdgePixelsIntegrateCoverage) {
  const CameraModel camera = PinholeCamera();
  CheckerboardRenderer renderer(camera);
  Checkerboard board{4, 3, 20.0, 20.0};
  CheckerboardExposure exposure;
  exposure.blur_sigma_px = 0.0;
  exposure.black_reflectance = 0.1;
  // Fronto-parallel at 1000 mm: 1 mm = 1 px. Inner corner (0, 0) at pixel (300.25, 200): the vertical
  // edge x = 0 crosses pixel column 300 at a quarter of its width from the left.
  Eigen::Isometry3d camera_from_board = Eigen::Isometry3d::Identity();
  camera_from_board.translation() = Eigen::Vector3d(-19.75, -40.0, 1000.0);
  const cv::Mat signal = renderer.RenderSignal(board, camera_from_board, exposure);
  // Row 210 is board y = 10, the first square row: black square (0, 0) spans x 0..20 (columns
  // 300.25..320.25), white square (1, 0) x 20..40. Pixel 320 covers [319.5, 320.5]: a quarter white.
  const int row = 210;
  const float black = signal.at<float>(row, 315);
  const float white = signal.at<float>(row, 325);
  const float edge = signal.at<float>(row, 320);
  EXPECT_NEAR(black / white, 0.1, 1e-3);
  EXPECT_NEAR(edge / white, 0.25 + 0.75 * 0.1, 0.01);
  // Off the board: no signal.
  EXPECT_EQ(signal.at<float>(10, 10), 0.0f);
}

TEST(CheckerboardRenderer, CornersFoundWhereTheLensProjectsThem) {
  // The paper's right camera (k3 = -10.3): the strongest distortion of the project.
  const StereoRig rig = PaperRig();
  const CameraModel& camera = rig.right;
  CheckerboardRenderer renderer(camera);
  Checkerboard board{9, 6, 40.0, 40.0};
  CheckerboardExposure exposure;
  Eigen::Isometry3d camera_from_board = Eigen::Isometry3d::Identity();
  camera_from_board.linear() =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  camera_from_board.translation() = Eigen::Vector3d(-80.0, -60.0, 1300.0);
  ASSERT_TRUE(BoardFullyVisible(camera, board, camera_from_board, 10.0));
  const cv::Mat image =
      ToEightBit(renderer.RenderSignal(board, camera_from_board, exposure), exposure.white_electrons);
  std::vector<cv::Point2f> found;
  ASSERT_TRUE(cv::findChessboardCornersSB(image, cv::Size(9, 6), found, cv::CALIB_CB_ACCURACY));
  const auto truth = ProjectBoardCorners(camera, board, camera_from_board);
  ASSERT_EQ(found.size(), truth.size());
  // The detector may start from either end of the board: align by the first corner.
  const bool reversed = (Eigen::Vector2d(found[0].x, found[0].y) - *truth.back()).norm() <
                        (Eigen::Vector2d(found[0].x, found[0].y) - *truth.front()).norm();
  double sum_squares = 0.0, worst = 0.0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    ASSERT_TRUE(truth[i].has_value());
    const cv::Point2f& f = found[reversed ? truth.size() - 1 - i : i];
    const double error = (Eigen::Vector2d(f.x, f.y) - *truth[i]).norm();
    sum_squares += error * error;
    worst = std::max(worst, error);
  }
  const double rms = std::sqrt(sum_squares / truth.size());
  // Noise-free render: what remains is the detector's own sub-pixel error, a few hundredths of a pixel.
  EXPECT_LT(rms, 0.1);
  EXPECT_LT(worst, 0.25);
  RecordProperty("corner_rms_px", std::to_string(rms));
}

TEST(CheckerboardRenderer, BoardVisibility) {
  const CameraModel camera = PinholeCamera();
  Checkerboard board{4, 3, 20.0, 20.0};
  Eigen::Isometry3d camera_from_board = Eigen::Isometry3d::Identity();
  camera_from_board.translation() = Eigen::Vector3d(-30, -20, 1000);
  EXPECT_TRUE(BoardFullyVisible(camera, board, camera_from_board, 5.0));
  // Seen from behind (board turned around its y axis): not visible.
  Eigen::Isometry3d turned = camera_from_board;
  turned.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  turned.translation() = Eigen::Vector3d(30, -20, 1000);
  EXPECT_FALSE(BoardFullyVisible(camera, board, turned, 5.0));
  // Partly outside the image.
  camera_from_board.translation().x() = 250.0;
  EXPECT_FALSE(BoardFullyVisible(camera, board, camera_from_board, 5.0));
}

}  // namespace
}  // namespace nir
