// ChArUco corner detection with OpenCV 4.6 contrib's aruco module (the pre-4.7 API): ArUco markers
// (Garrido-Jurado, Munoz-Salinas, Madrid-Cuevas & Marin-Jimenez, "Automatic generation and detection of
// highly reliable fiducial markers under occlusion", Pattern Recognition 47(6), 2014) found by
// cv::aruco::detectMarkers, missed ones recovered from the board layout (refineDetectedMarkers), then
// the chessboard corners between them interpolated by local homographies and refined to sub-pixel
// (interpolateCornersCharuco), as OpenCV's tutorial "Detection of ChArUco Board Corners" describes.
// Every corner carries its ChArUco id, so a board that is partly hidden or partly outside the image
// still yields the corners that are seen.
#pragma once

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/core.hpp>
#include <vector>

#include "Calibration/calibration_target.h"

namespace nir {

// Corners of a board in one image: pixel coordinates (OpenCV convention) and corner ids (indices into
// CalibrationTarget::ObjectPoints()), ascending.
struct DetectedCorners {
  std::vector<cv::Point2f> points;
  std::vector<int> ids;
};

// OpenCV's board for a ChArUco target (throws std::invalid_argument for a checkerboard).
cv::Ptr<cv::aruco::CharucoBoard> MakeCharucoBoard(const CalibrationTarget& target);

class CharucoDetector {
 public:
  explicit CharucoDetector(const CalibrationTarget& target);
  // 8- or 16-bit mono image. Empty if no corner was identified.
  DetectedCorners Detect(const cv::Mat& image) const;
  const cv::Ptr<cv::aruco::CharucoBoard>& board() const { return board_; }

 private:
  void RefineCorners(const cv::Mat& gray, const std::vector<std::vector<cv::Point2f>>& marker_corners,
                     const std::vector<int>& marker_ids, std::vector<int>* ids,
                     std::vector<cv::Point2f>* corners) const;

  CalibrationTarget target_;
  cv::Ptr<cv::aruco::CharucoBoard> board_;
  cv::Ptr<cv::aruco::DetectorParameters> parameters_;
};

}  // namespace nir
