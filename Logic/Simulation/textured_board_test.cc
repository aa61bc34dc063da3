// Boards printed from an image (TexturedBoard, the renderer's path for ChArUco boards) against
// independent truth: the analytic checkerboard shading of the same board, exact area coverage of an
// edge, and the visibility fractions of the partly visible views the sequence sampler promises.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "Geometry/stereo_rig.h"
#include "Simulation/checkerboard_renderer.h"
#include "Simulation/checkerboard_sequence.h"

namespace nir {
namespace {

CameraModel BoardCamera() {
  Eigen::Matrix3d k;
  k << 1000, 0, 320, 0, 1000, 240, 0, 0, 1;
  return CameraModel(k, {}, 640, 480);
}

// The image of `board` (border included) at `per_square` texels per square, by its ShadeAt.
TexturedBoard TextureOf(const Checkerboard& board, int per_square) {
  const double texel = board.square_mm / per_square;
  const auto outer = board.OuterCorners();
  const int cols = static_cast<int>(std::lround((outer[2].x() - outer[0].x()) / texel));
  const int rows = static_cast<int>(std::lround((outer[2].y() - outer[0].y()) / texel));
  cv::Mat image(rows, cols, CV_8UC1);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const double x = outer[0].x() + (c + 0.5) * texel, y = outer[0].y() + (r + 0.5) * texel;
      image.at<std::uint8_t>(r, c) = board.ShadeAt(x, y) == 1 ? 255 : 0;
    }
  }
  return TexturedBoard(image, texel, outer[0].head<2>(), board.InnerCorners(), "test", "test");
}

TEST(TexturedBoard, ShadesTexelsAndTellsUniformBoxes) {
  cv::Mat image(4, 6, CV_8UC1, cv::Scalar(255));
  image(cv::Rect(0, 0, 3, 2)).setTo(0);  // black block: columns 0-2, rows 0-1
  image.at<std::uint8_t>(3, 5) = 100;    // below 128: black
  const TexturedBoard board(image, 2.0, Eigen::Vector2d(-4.0, 10.0), {}, "test", "");
  // Texel (c, r) covers x in [-4 + 2c, -2 + 2c), y in [10 + 2r, 12 + 2r).
  EXPECT_EQ(board.ShadeAt(-3.0, 11.0), 0);
  EXPECT_EQ(board.ShadeAt(1.99, 13.99), 0);   // texel (2, 1)
  EXPECT_EQ(board.ShadeAt(2.0, 11.0), 1);     // texel (3, 0)
  EXPECT_EQ(board.ShadeAt(7.0, 17.0), 0);     // texel (5, 3), value 100
  EXPECT_EQ(board.ShadeAt(-4.01, 11.0), -1);  // off the board
  EXPECT_EQ(board.ShadeAt(8.0, 11.0), -1);
  EXPECT_EQ(board.UniformShade({-3.9, 10.1}, {1.9, 13.9}), std::optional<int>(0));
  EXPECT_EQ(board.UniformShade({2.1, 10.1}, {7.9, 13.9}), std::optional<int>(1));
  EXPECT_EQ(board.UniformShade({1.0, 10.1}, {3.0, 11.0}), std::nullopt);    // black and white
  EXPECT_EQ(board.UniformShade({-5.0, 10.1}, {-3.0, 11.0}), std::nullopt);  // partly off
  EXPECT_EQ(board.UniformShade({20.0, 30.0}, {21.0, 31.0}), std::optional<int>(-1));
  const auto outer = board.OuterCorners();
  EXPECT_TRUE(outer[2].isApprox(Eigen::Vector3d(8.0, 18.0, 0.0)));
}

TEST(TexturedBoard, RendersAsTheAnalyticCheckerboard) {
  // The same board shaded analytically and sampled from its image (4 texels per mm, edges on texel
  // boundaries) must give the same signal: same footprints, same area coverage, same shading.
  const CameraModel camera = BoardCamera();
  const CheckerboardRenderer renderer(camera);
  const Checkerboard board{4, 3, 20.0, 20.0};
  const TexturedBoard textured = TextureOf(board, 80);
  Eigen::Isometry3d camera_from_board = Eigen::Isometry3d::Identity();
  camera_from_board.linear() =
      Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 2, 0).normalized()).toRotationMatrix() *
      Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  camera_from_board.translation() = Eigen::Vector3d(-40.0, -30.0, 900.0);
  CheckerboardExposure exposure;
  exposure.blur_sigma_px = 0.0;
  const cv::Mat analytic = renderer.RenderSignal(board, camera_from_board, exposure);
  const cv::Mat sampled = renderer.RenderSignal(PlanarBoard(textured), camera_from_board, exposure);
  double white = 0.0;
  cv::minMaxLoc(analytic, nullptr, &white);
  ASSERT_GT(white, 1000.0);
  EXPECT_GT(cv::countNonZero(sampled), 10000);
  // Identical but for samples exactly on an edge (either side, 1/64 of a pixel's signal), and at the
  // outer corners of the squares' rectangle, where the analytic path treats a footprint whose four
  // corners lie in the white border as uniform although a corner of a square reaches into it (its
  // border region is not convex): there the image is the exact one.
  const cv::Mat differs = cv::abs(analytic - sampled) > white / 64.0 + 1e-3;
  std::vector<cv::Point> pixels;
  cv::findNonZero(differs, pixels);
  EXPECT_LE(pixels.size(), 4u);
  const double s = board.square_mm;
  const std::vector<Eigen::Vector3d> rectangle = {{-s, -s, 0},
                                                  {board.inner_cols * s, -s, 0},
                                                  {board.inner_cols * s, board.inner_rows * s, 0},
                                                  {-s, board.inner_rows * s, 0}};
  for (const cv::Point& p : pixels) {
    double nearest = 1e9;
    for (const auto& corner : rectangle) {
      const auto q = camera.Project(camera_from_board * corner);
      if (q) nearest = std::min(nearest, (*q - Eigen::Vector2d(p.x, p.y)).norm());
    }
    EXPECT_LT(nearest, 1.5) << "pixel " << p;
  }
  EXPECT_LT(cv::norm(analytic, sampled, cv::NORM_L1) / cv::norm(analytic, cv::NORM_L1), 1e-4);
}

TEST(TexturedBoard, EdgePixelsIntegrateCoverage) {
  // A vertical black/white edge at board x = 0, fronto-parallel at 1000 mm (1 mm = 1 px), placed so
  // that it crosses pixel column 300 a quarter of the way in: that pixel is a quarter white.
  cv::Mat image(40, 80, CV_8UC1, cv::Scalar(255));
  image(cv::Rect(0, 0, 40, 40)).setTo(0);  // x < 0 black (texels of 0.5 mm, origin x = -20)
  const TexturedBoard board(image, 0.5, Eigen::Vector2d(-20.0, -10.0), {}, "test", "");
  const CameraModel camera = BoardCamera();
  const CheckerboardRenderer renderer(camera);
  CheckerboardExposure exposure;
  exposure.blur_sigma_px = 0.0;
  exposure.black_reflectance = 0.1;
  Eigen::Isometry3d camera_from_board = Eigen::Isometry3d::Identity();
  // Board x = 0 at pixel u = 299.75 (pixel 300 spans [299.5, 300.5]).
  camera_from_board.translation() = Eigen::Vector3d(-20.25, 0.0, 1000.0);
  const cv::Mat signal = renderer.RenderSignal(board, camera_from_board, exposure);
  const float black = signal.at<float>(245, 290), white = signal.at<float>(245, 310);
  EXPECT_NEAR(black / white, 0.1, 1e-3);
  EXPECT_NEAR(signal.at<float>(245, 300) / white, 0.75 + 0.25 * 0.1, 0.01);
  EXPECT_EQ(signal.at<float>(245, 330), 0.0f);  // beyond the board (x > 20)
}

TEST(BoardSequence, PartialViewsHangOverTheImages) {
  const StereoRig rig = PaperRig();
  BoardSequenceOptions options;
  options.board = Checkerboard{9, 6, 50.0, 50.0};
  options.views = 3;
  options.partial_views = 6;
  options.seed = 9;
  const auto poses = SampleBoardPoses(rig, options);
  ASSERT_EQ(poses.size(), 9u);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Isometry3d right_pose = rig.right_from_left * poses[i];
    int left = 0, right = 0;
    for (const auto& c : BoardCorners(options.board)) {
      left += rig.left.Project(poses[i] * c, options.margin_px) ? 1 : 0;
      right += rig.right.Project(right_pose * c, options.margin_px) ? 1 : 0;
    }
    if (i < 3) {
      EXPECT_TRUE(BoardFullyVisible(rig.left, options.board, poses[i], options.margin_px)) << i;
      EXPECT_TRUE(BoardFullyVisible(rig.right, options.board, right_pose, options.margin_px)) << i;
    } else {
      const double fraction = std::min(left, right) / 54.0;
      EXPECT_GE(fraction, options.partial_min_fraction) << i;
      EXPECT_LE(fraction, options.partial_max_fraction) << i;
    }
  }
}

}  // namespace
}  // namespace nir
