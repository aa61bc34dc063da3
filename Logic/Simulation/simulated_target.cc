// Calibration target -> simulated board. ChArUco image from OpenCV's CharucoBoard::draw (OpenCV 4.6
// contrib aruco; markers of Garrido-Jurado et al., Pattern Recognition 2014); checkerboard geometry
// per Zhang 2000. See simulated_target.h.
#include "Simulation/simulated_target.h"

#include <cmath>
#include <opencv2/core.hpp>
#include <stdexcept>

#include "Calibration/charuco_detection.h"

namespace nir {

cv::Mat DrawCharucoTarget(const CalibrationTarget& target, int texels_per_square) {
  if (texels_per_square < 8) throw std::invalid_argument("ChArUco image: too few texels per square");
  cv::Mat image;
  // No margin: square (i, j) covers texels [i n, (i + 1) n) x [j n, (j + 1) n) exactly; one border
  // bit around each marker, as OpenCV prints them.
  MakeCharucoBoard(target)->draw(
      cv::Size(target.squares_x() * texels_per_square, target.squares_y() * texels_per_square), image,
      0, 1);
  return image;
}

PlanarBoard SimulatedBoardFor(const CalibrationTarget& target, double texel_mm) {
  if (!target.is_charuco()) {
    Checkerboard board;
    board.inner_cols = target.inner_cols;
    board.inner_rows = target.inner_rows;
    board.square_mm = target.square_mm;
    board.border_mm = target.square_mm;
    return board;
  }
  if (!(texel_mm > 0.0)) throw std::invalid_argument("ChArUco image: texel size must be positive");
  const int per_square = std::max(8, static_cast<int>(std::lround(target.square_mm / texel_mm)));
  // One square of white border on every side, as the checkerboard has.
  const double total_texels = static_cast<double>(per_square) * per_square *
                              (target.squares_x() + 2) * (target.squares_y() + 2);
  if (total_texels > 64e6) {
    throw std::invalid_argument("ChArUco image: " + target.ToString() + " at " +
                                std::to_string(texel_mm) + " mm per texel is too large to render");
  }
  cv::Mat image;
  cv::copyMakeBorder(DrawCharucoTarget(target, per_square), image, per_square, per_square,
                     per_square, per_square, cv::BORDER_CONSTANT, cv::Scalar(255));
  const double pitch = target.square_mm / per_square;
  // ObjectPoints() in double precision: corner (i, j) at ((i + 1) s, (j + 1) s).
  std::vector<Eigen::Vector3d> corners;
  for (int j = 0; j < target.inner_rows; ++j) {
    for (int i = 0; i < target.inner_cols; ++i) {
      corners.emplace_back((i + 1) * target.square_mm, (j + 1) * target.square_mm, 0.0);
    }
  }
  return TexturedBoard(image, pitch, Eigen::Vector2d(-target.square_mm, -target.square_mm),
                       std::move(corners), "charuco", target.ToString());
}

}  // namespace nir
