// Calibration target spelling and geometry: Zhang 2000 (planar target, Z = 0 on the board); ChArUco
// layout and dictionaries as OpenCV 4.6 contrib's aruco module defines them (CharucoBoard::create,
// getPredefinedDictionary; ArUco markers: Garrido-Jurado et al., Pattern Recognition 2014).
#include "Calibration/calibration_target.h"

#include <cmath>
#include <opencv2/aruco/dictionary.hpp>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace nir {
namespace {

// OpenCV's predefined dictionaries, spelled as in opencv2/aruco/dictionary.hpp.
const std::vector<std::pair<std::string, int>>& Dictionaries() {
  namespace aruco = cv::aruco;
  static const std::vector<std::pair<std::string, int>> table = {
      {"DICT_4X4_50", aruco::DICT_4X4_50},       {"DICT_4X4_100", aruco::DICT_4X4_100},
      {"DICT_4X4_250", aruco::DICT_4X4_250},     {"DICT_4X4_1000", aruco::DICT_4X4_1000},
      {"DICT_5X5_50", aruco::DICT_5X5_50},       {"DICT_5X5_100", aruco::DICT_5X5_100},
      {"DICT_5X5_250", aruco::DICT_5X5_250},     {"DICT_5X5_1000", aruco::DICT_5X5_1000},
      {"DICT_6X6_50", aruco::DICT_6X6_50},       {"DICT_6X6_100", aruco::DICT_6X6_100},
      {"DICT_6X6_250", aruco::DICT_6X6_250},     {"DICT_6X6_1000", aruco::DICT_6X6_1000},
      {"DICT_7X7_50", aruco::DICT_7X7_50},       {"DICT_7X7_100", aruco::DICT_7X7_100},
      {"DICT_7X7_250", aruco::DICT_7X7_250},     {"DICT_7X7_1000", aruco::DICT_7X7_1000},
      {"DICT_ARUCO_ORIGINAL", aruco::DICT_ARUCO_ORIGINAL},
      {"DICT_APRILTAG_16h5", aruco::DICT_APRILTAG_16h5},
      {"DICT_APRILTAG_25h9", aruco::DICT_APRILTAG_25h9},
      {"DICT_APRILTAG_36h10", aruco::DICT_APRILTAG_36h10},
      {"DICT_APRILTAG_36h11", aruco::DICT_APRILTAG_36h11}};
  return table;
}

const char* kNumber = R"(([0-9]*\.?[0-9]+(?:[eE][-+]?\d+)?))";

const char* kCheckerboardForm =
    "checkerboard:COLSxROWS:SQUARE_MM (inner corners, square side in mm), e.g. checkerboard:9x6:40";
const char* kCharucoForm =
    "charuco:SQUARESXxSQUARESY:SQUARE_MM:MARKER_MM[:DICT] (squares, not inner corners; square and "
    "marker sides in mm; DICT an OpenCV dictionary name, default DICT_4X4_50), e.g. "
    "charuco:10x7:50:37.5";

double ParseSize(const std::string& text, const std::string& where) {
  try {
    return std::stod(text);
  } catch (const std::exception&) {
    throw std::invalid_argument(where + ": numbers out of range");
  }
}

int ParseCount(const std::string& text, const std::string& where) {
  try {
    return std::stoi(text);
  } catch (const std::exception&) {
    throw std::invalid_argument(where + ": numbers out of range");
  }
}

CalibrationTarget ParseCheckerboard(const std::string& spec, const std::string& where) {
  static const std::regex pattern(std::string(R"(checkerboard:(\d+)x(\d+):)") + kNumber);
  std::smatch match;
  if (!std::regex_match(spec, match, pattern)) {
    throw std::invalid_argument(where + ": expected " + kCheckerboardForm);
  }
  CalibrationTarget target;
  target.inner_cols = ParseCount(match[1], where);
  target.inner_rows = ParseCount(match[2], where);
  target.square_mm = ParseSize(match[3], where);
  if (target.inner_cols < 3 || target.inner_rows < 3 || target.inner_cols > 100 ||
      target.inner_rows > 100) {
    throw std::invalid_argument(where + ": inner corners per side must be 3..100");
  }
  if (!(target.square_mm > 0.0) || !std::isfinite(target.square_mm)) {
    throw std::invalid_argument(where + ": square size must be positive (mm)");
  }
  return target;
}

CalibrationTarget ParseCharuco(const std::string& spec, const std::string& where) {
  static const std::regex pattern(std::string(R"(charuco:(\d+)x(\d+):)") + kNumber + ":" +
                                  kNumber + R"((?::([A-Za-z0-9_]+))?)");
  std::smatch match;
  if (!std::regex_match(spec, match, pattern)) {
    throw std::invalid_argument(where + ": expected " + kCharucoForm);
  }
  CalibrationTarget target;
  target.kind = TargetKind::kCharuco;
  const int squares_x = ParseCount(match[1], where);
  const int squares_y = ParseCount(match[2], where);
  target.square_mm = ParseSize(match[3], where);
  target.marker_mm = ParseSize(match[4], where);
  target.dictionary = match[5].matched ? match[5].str() : std::string(kDefaultCharucoDictionary);
  if (squares_x < 3 || squares_y < 3 || squares_x > 100 || squares_y > 100) {
    throw std::invalid_argument(where + ": squares per side must be 3..100 (a ChArUco board counts "
                                "squares, not inner corners)");
  }
  target.inner_cols = squares_x - 1;
  target.inner_rows = squares_y - 1;
  if (!(target.square_mm > 0.0) || !std::isfinite(target.square_mm)) {
    throw std::invalid_argument(where + ": square size must be positive (mm)");
  }
  if (!(target.marker_mm > 0.0) || !(target.marker_mm < target.square_mm)) {
    throw std::invalid_argument(where + ": marker size must be positive and smaller than the square (mm)");
  }
  for (const auto& [name, id] : Dictionaries()) {
    if (name == target.dictionary) target.dictionary_id = id;
  }
  if (target.dictionary_id < 0) {
    std::string names;
    for (const auto& entry : Dictionaries()) names += (names.empty() ? "" : ", ") + entry.first;
    throw std::invalid_argument(where + ": unknown dictionary '" + target.dictionary +
                                "' (OpenCV's names: " + names + ")");
  }
  // Square (0, 0) is black; every white square holds one marker, ids 0, 1, ... row by row.
  const int markers = squares_x * squares_y / 2;
  const int available = cv::aruco::getPredefinedDictionary(target.dictionary_id)->bytesList.rows;
  if (markers > available) {
    throw std::invalid_argument(where + ": a " + std::to_string(squares_x) + "x" +
                                std::to_string(squares_y) + " board needs " +
                                std::to_string(markers) + " markers but " + target.dictionary +
                                " has only " + std::to_string(available));
  }
  return target;
}

}  // namespace

std::vector<std::string> CharucoDictionaryNames() {
  std::vector<std::string> names;
  for (const auto& entry : Dictionaries()) names.push_back(entry.first);
  return names;
}

std::vector<cv::Point3f> CalibrationTarget::ObjectPoints() const {
  const double offset = is_charuco() ? square_mm : 0.0;
  std::vector<cv::Point3f> points;
  for (int j = 0; j < inner_rows; ++j) {
    for (int i = 0; i < inner_cols; ++i) {
      points.emplace_back(static_cast<float>(i * square_mm + offset),
                          static_cast<float>(j * square_mm + offset), 0.f);
    }
  }
  return points;
}

std::string CalibrationTarget::ToString() const {
  std::ostringstream out;
  if (is_charuco()) {
    out << "charuco:" << squares_x() << "x" << squares_y() << ":" << square_mm << ":" << marker_mm
        << ":" << dictionary;
  } else {
    out << "checkerboard:" << inner_cols << "x" << inner_rows << ":" << square_mm;
  }
  return out.str();
}

CalibrationTarget ParseCalibrationTarget(const std::string& spec) {
  const std::string where = "--board '" + spec + "'";
  if (spec.rfind("checkerboard:", 0) == 0) return ParseCheckerboard(spec, where);
  if (spec.rfind("charuco:", 0) == 0) return ParseCharuco(spec, where);
  throw std::invalid_argument(where + ": expected " + kCheckerboardForm + ", or " + kCharucoForm);
}

}  // namespace nir
