// Planar calibration targets for Zhang's method (Z. Zhang, "A flexible new technique for camera
// calibration", IEEE TPAMI 22(11), 2000): the board's geometry and its command-line spelling
// `checkerboard:COLSxROWS:SQUARE_MM` (inner corners, as OpenCV counts them; docs/interfaces.md).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace nir {

struct CalibrationTarget {
  int inner_cols = 0;      // corners per row
  int inner_rows = 0;      // corners per column
  double square_mm = 0.0;

  cv::Size pattern_size() const { return {inner_cols, inner_rows}; }
  // Inner corner (i, j) at (i s, j s, 0), row by row: the order findChessboardCorners returns.
  std::vector<cv::Point3f> ObjectPoints() const;
  std::string ToString() const;  // the spec it parses from
};

// Throws std::invalid_argument naming what is wrong (format, corner counts 3..100, square > 0).
CalibrationTarget ParseCalibrationTarget(const std::string& spec);

}  // namespace nir
