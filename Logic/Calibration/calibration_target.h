// Planar calibration targets for Zhang's method (Z. Zhang, "A flexible new technique for camera
// calibration", IEEE TPAMI 22(11), 2000): the board's geometry and its command-line spelling
// (docs/interfaces.md):
// - `checkerboard:COLSxROWS:SQUARE_MM` (inner corners, as OpenCV counts them);
// - `charuco:SQUARESXxSQUARESY:SQUARE_MM:MARKER_MM[:DICT]` (squares, not inner corners): a chessboard
//   with an ArUco marker (Garrido-Jurado et al., "Automatic generation and detection of highly reliable
//   fiducial markers under occlusion", Pattern Recognition 47(6), 2014) in every white square, laid out
//   as OpenCV's aruco module does (cv::aruco::CharucoBoard, OpenCV 4.6 contrib; OpenCV tutorial
//   "Detection of ChArUco Board Corners"). DICT is an OpenCV predefined dictionary, default DICT_4X4_50.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace nir {

enum class TargetKind { kCheckerboard, kCharuco };

struct CalibrationTarget {
  TargetKind kind = TargetKind::kCheckerboard;
  // Inner corners per row and per column. A ChArUco board of SX x SY squares has (SX-1) x (SY-1).
  int inner_cols = 0;
  int inner_rows = 0;
  double square_mm = 0.0;
  // ChArUco only: marker side (mm) and OpenCV's predefined dictionary (name and
  // cv::aruco::PREDEFINED_DICTIONARY_NAME value).
  double marker_mm = 0.0;
  std::string dictionary;
  int dictionary_id = -1;

  bool is_charuco() const { return kind == TargetKind::kCharuco; }
  int squares_x() const { return inner_cols + 1; }
  int squares_y() const { return inner_rows + 1; }
  int corner_count() const { return inner_cols * inner_rows; }
  cv::Size pattern_size() const { return {inner_cols, inner_rows}; }
  // Inner corners in the board frame (Z = 0), indexed by corner id, row by row.
  // Checkerboard: corner (i, j) at (i s, j s), the order findChessboardCorners returns.
  // ChArUco: OpenCV's charuco corner ids and object points, corner (i, j) = id j (SX-1) + i at
  // ((i+1) s, (j+1) s): the board's outer corner is the origin, x along the squares of a row, y down
  // the rows, square (0, 0) black.
  std::vector<cv::Point3f> ObjectPoints() const;
  std::string ToString() const;  // the spec it parses from (ChArUco with its dictionary)
};

// The default ChArUco dictionary, and the OpenCV names accepted.
inline constexpr const char* kDefaultCharucoDictionary = "DICT_4X4_50";
std::vector<std::string> CharucoDictionaryNames();

// Throws std::invalid_argument naming what is wrong: format; corner counts 3..100 (checkerboard) or
// squares 3..100 per side (ChArUco); sizes positive and the marker smaller than the square; an unknown
// dictionary, or one with fewer markers than the board's white squares.
CalibrationTarget ParseCalibrationTarget(const std::string& spec);

}  // namespace nir
