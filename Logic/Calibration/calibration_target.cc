// Checkerboard target spelling and geometry: Zhang 2000 (planar target, Z = 0 on the board).
#include "Calibration/calibration_target.h"

#include <cmath>
#include <regex>
#include <sstream>
#include <stdexcept>

namespace nir {

std::vector<cv::Point3f> CalibrationTarget::ObjectPoints() const {
  std::vector<cv::Point3f> points;
  for (int j = 0; j < inner_rows; ++j) {
    for (int i = 0; i < inner_cols; ++i) {
      points.emplace_back(static_cast<float>(i * square_mm), static_cast<float>(j * square_mm), 0.f);
    }
  }
  return points;
}

std::string CalibrationTarget::ToString() const {
  std::ostringstream out;
  out << "checkerboard:" << inner_cols << "x" << inner_rows << ":" << square_mm;
  return out.str();
}

CalibrationTarget ParseCalibrationTarget(const std::string& spec) {
  static const std::regex pattern(R"(checkerboard:(\d+)x(\d+):([0-9]*\.?[0-9]+(?:[eE][-+]?\d+)?))");
  std::smatch match;
  const std::string where = "--board '" + spec + "'";
  if (!std::regex_match(spec, match, pattern)) {
    throw std::invalid_argument(where + ": expected checkerboard:COLSxROWS:SQUARE_MM (inner corners, "
                                "square side in mm), e.g. checkerboard:9x6:40");
  }
  CalibrationTarget target;
  try {
    target.inner_cols = std::stoi(match[1]);
    target.inner_rows = std::stoi(match[2]);
    target.square_mm = std::stod(match[3]);
  } catch (const std::exception&) {
    throw std::invalid_argument(where + ": numbers out of range");
  }
  if (target.inner_cols < 3 || target.inner_rows < 3 || target.inner_cols > 100 ||
      target.inner_rows > 100) {
    throw std::invalid_argument(where + ": inner corners per side must be 3..100");
  }
  if (!(target.square_mm > 0.0) || !std::isfinite(target.square_mm)) {
    throw std::invalid_argument(where + ": square size must be positive (mm)");
  }
  return target;
}

}  // namespace nir
