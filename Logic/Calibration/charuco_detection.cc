// ChArUco detection: ArUco markers after Garrido-Jurado et al., Pattern Recognition 2014, as
// implemented by OpenCV 4.6 contrib (cv::aruco::detectMarkers, refineDetectedMarkers,
// interpolateCornersCharuco; OpenCV tutorial "Detection of ChArUco Board Corners"). See
// charuco_detection.h.
#include "Calibration/charuco_detection.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace nir {
namespace {

cv::Mat EightBit(const cv::Mat& image) {
  if (image.type() == CV_8UC1) return image;
  if (image.type() != CV_16UC1) {
    throw std::invalid_argument("ChArUco detection needs an 8- or 16-bit mono image");
  }
  double max_value = 0.0;
  cv::minMaxLoc(image, nullptr, &max_value);
  cv::Mat gray;
  image.convertTo(gray, CV_8U, max_value > 0 ? 255.0 / max_value : 1.0);
  return gray;
}

// Smallest max(|dx|, |dy|) from p to the closed polygon's outline (edges sampled finely).
float ChebyshevDistanceToOutline(const cv::Point2f& p, const std::vector<cv::Point2f>& polygon) {
  constexpr int kSamples = 64;
  float best = std::numeric_limits<float>::max();
  for (std::size_t e = 0; e < polygon.size(); ++e) {
    const cv::Point2f& a = polygon[e];
    const cv::Point2f& b = polygon[(e + 1) % polygon.size()];
    for (int s = 0; s <= kSamples; ++s) {
      const cv::Point2f q = a + (b - a) * (static_cast<float>(s) / kSamples);
      best = std::min(best, std::max(std::abs(q.x - p.x), std::abs(q.y - p.y)));
    }
  }
  return best;
}

}  // namespace

cv::Ptr<cv::aruco::CharucoBoard> MakeCharucoBoard(const CalibrationTarget& target) {
  if (!target.is_charuco()) throw std::invalid_argument("not a ChArUco target: " + target.ToString());
  return cv::aruco::CharucoBoard::create(
      target.squares_x(), target.squares_y(), static_cast<float>(target.square_mm),
      static_cast<float>(target.marker_mm),
      cv::aruco::getPredefinedDictionary(target.dictionary_id));
}

CharucoDetector::CharucoDetector(const CalibrationTarget& target)
    : target_(target),
      board_(MakeCharucoBoard(target)),
      parameters_(cv::aruco::DetectorParameters::create()) {
  // OpenCV's defaults. (Sub-pixel marker corners, CORNER_REFINE_SUBPIX, made the chessboard corners
  // no better on our renders and dropped more of them on boards with large markers.)
}

void CharucoDetector::RefineCorners(const cv::Mat& gray,
                                    const std::vector<std::vector<cv::Point2f>>& marker_corners,
                                    const std::vector<int>& marker_ids, std::vector<int>* corner_ids,
                                    std::vector<cv::Point2f>* corners) const {
  // OpenCV 4.6's interpolateCornersCharuco returns its sub-pixel corners shifted by (+0.5, +0.5) px
  // (opencv_contrib PR 3024 shifts the points around cornerSubPix, which needs no shift; OpenCV
  // issue 25539, fixed after 4.6 by opencv PR 28380). Measured on our renders: close to +0.5 px in x
  // and y, and now and then a corner pulled onto a marker's corner (2 of 1080, 4.6 and 7.0 px off,
  // on boards whose markers fill 3/4 of the square). The corners OpenCV identifies are therefore
  // located again, in OpenCV's pixel convention (centres at integers): from the adjacent markers'
  // local homography, refined by cornerSubPix in a window that stays clear of those markers, so that
  // no marker edge pulls the saddle point.
  const std::vector<int> ids = *corner_ids;
  std::vector<bool> keep(ids.size(), true);
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const int id = ids[k];
    // The adjacent markers (the two white squares touching the corner) that were detected.
    std::vector<cv::Point2f> board_points, image_points;
    for (int marker_index : board_->nearestMarkerIdx[id]) {
      const auto found = std::find(marker_ids.begin(), marker_ids.end(), board_->ids[marker_index]);
      if (found == marker_ids.end()) continue;
      const std::vector<cv::Point2f>& quad = marker_corners[found - marker_ids.begin()];
      for (int c = 0; c < 4; ++c) {
        const cv::Point3f& o = board_->objPoints[marker_index][c];
        board_points.emplace_back(o.x, o.y);
        image_points.push_back(quad[c]);
      }
    }
    if (board_points.empty()) {
      keep[k] = false;
      continue;
    }
    // Start from where the markers' local homography puts the corner (the interpolation OpenCV's
    // ChArUco documentation describes), not from OpenCV's refined point: that one is off by half a
    // pixel, and now and then sits on a marker's corner instead.
    const cv::Mat homography = cv::findHomography(board_points, image_points);
    if (homography.empty()) {
      keep[k] = false;
      continue;
    }
    const cv::Point3f& o = board_->chessboardCorners[id];
    std::vector<cv::Point2f> predicted;
    cv::perspectiveTransform(std::vector<cv::Point2f>{{o.x, o.y}}, predicted, homography);
    // Half-width of a square window about the corner that stays clear of the adjacent markers
    // (convex quadrilaterals): 0.7 of the smallest Chebyshev distance to their outlines, which leaves
    // room for the blur of their edges (PSF, pixel footprint) and for the curvature of their sides
    // under the lens, which the straight outline ignores. Below 2 px no clean window exists (far,
    // tilted boards whose markers nearly fill the squares): the corner is dropped.
    float clearance = std::numeric_limits<float>::max();
    for (std::size_t q = 0; q < image_points.size(); q += 4) {
      const std::vector<cv::Point2f> quad(image_points.begin() + q, image_points.begin() + q + 4);
      clearance = std::min(clearance, ChebyshevDistanceToOutline(predicted[0], quad));
    }
    const float reach = 0.7f * clearance;
    if (reach < 2.f) {
      keep[k] = false;
      continue;
    }
    const int half_window = std::min(static_cast<int>(reach), 10);
    std::vector<cv::Point2f> point = predicted;
    cv::cornerSubPix(gray, point, cv::Size(half_window, half_window), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-4));
    // A corner that wandered off by more than its window found another feature: dropped.
    if (cv::norm(point[0] - predicted[0]) > half_window) keep[k] = false;
    (*corners)[k] = point[0];
  }
  std::vector<cv::Point2f> kept_corners;
  std::vector<int> kept_ids;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    if (!keep[k]) continue;
    kept_corners.push_back((*corners)[k]);
    kept_ids.push_back(ids[k]);
  }
  *corners = std::move(kept_corners);
  *corner_ids = std::move(kept_ids);
}

DetectedCorners CharucoDetector::Detect(const cv::Mat& image) const {
  const cv::Mat gray = EightBit(image);
  std::vector<std::vector<cv::Point2f>> marker_corners, rejected;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(gray, board_->dictionary, marker_corners, marker_ids, parameters_,
                           rejected);
  if (marker_ids.empty()) return {};
  // Markers missed at first, looked for where the board's layout puts them.
  cv::aruco::refineDetectedMarkers(gray, board_, marker_corners, marker_ids, rejected);
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, gray, board_, corners, ids);
  RefineCorners(gray, marker_corners, marker_ids, &ids, &corners);
  DetectedCorners result;
  std::vector<std::size_t> order(ids.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return ids[a] < ids[b]; });
  for (std::size_t k : order) {
    result.points.push_back(corners[k]);
    result.ids.push_back(ids[k]);
  }
  return result;
}

}  // namespace nir
