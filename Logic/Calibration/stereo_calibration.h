// Stereo calibration as the paper did it (sec. 2.2): Zhang's method (Z. Zhang, TPAMI 2000) for each
// camera alone (cv::calibrateCamera), then the stereo pair (cv::stereoCalibrate) seeded by those
// results: first with the intrinsics fixed, then all parameters refined together (unless views seen
// by one camera alone make the mono intrinsics the better ones). Views whose
// reprojection error is far above the others' are dropped (and named); the stereo reprojection RMS
// and the epipolar error of the corners are reported. Input that cannot calibrate is refused with the
// reason: too few views with the board in both images, or boards all in nearly the same orientation
// (Zhang's degenerate case: parallel planes). A ChArUco board's corners carry ids: a view counts with
// the corners it shows (at least min_corners), and the pair is calibrated from the corners seen in
// both images, matched by id.
#pragma once

#include <functional>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "Calibration/calibration_target.h"
#include "Geometry/stereo_rig.h"
#include "Sequence/stereo_frame.h"

namespace nir {

class SequenceReader;

// Corners of one stereo exposure; a side is empty where the board was not found. Checkerboard: all
// corners in ObjectPoints() order, ids empty. ChArUco: the corners identified and their ids
// (indices into ObjectPoints()), one id per point.
struct StereoBoardView {
  std::string name;
  std::vector<cv::Point2f> left;
  std::vector<cv::Point2f> right;
  std::vector<int> left_ids;
  std::vector<int> right_ids;
};

// kClassic: findChessboardCorners on a half-size image, then cornerSubPix at full size (fast);
// kSectorBased: findChessboardCornersSB (Duda & Frese 2018) at full size (slower, ~1 s per image).
enum class CornerDetector { kClassic, kSectorBased };

// Finds the inner corners (sub-pixel) in an 8- or 16-bit mono image; empty if the board is not
// (entirely) found.
std::vector<cv::Point2f> DetectCheckerboardCorners(const cv::Mat& image,
                                                   const CalibrationTarget& target,
                                                   CornerDetector detector =
                                                       CornerDetector::kClassic);

using CalibrationProgress = std::function<void(const std::string& message)>;

// Detects the target in both images of a frame: checkerboard corners (all or none) with `detector`,
// or ChArUco corners with their ids (charuco_detection.h).
StereoBoardView DetectStereoBoardView(const StereoFrame& frame, const CalibrationTarget& target,
                                      CornerDetector detector = CornerDetector::kClassic);

// Detects the board in every frame of a sequence (both images), reporting progress per frame.
std::vector<StereoBoardView> DetectStereoBoardViews(const SequenceReader& sequence,
                                                    const CalibrationTarget& target,
                                                    CornerDetector detector,
                                                    const CalibrationProgress& progress = {});

struct StereoCalibrationOptions {
  int min_views = 6;                 // usable views (board in both images, not outliers)
  // ChArUco: fewest corners a view must show in one image to count for that camera, and in both
  // images (same ids) to count for the pair; they must not lie along one line.
  int min_corners = 12;
  double min_tilt_spread_deg = 15.0; // largest angle between two board normals
  // A view is an outlier if its RMS exceeds outlier_factor x the median view RMS and
  // outlier_floor_px (so that a uniformly good set drops nothing).
  double outlier_factor = 3.0;
  double outlier_floor_px = 0.5;
  int max_iterations = 100;
};

struct CalibrationViewReport {
  std::string name;
  bool found_left = false;
  bool found_right = false;
  double rms_left_px = -1.0;    // -1 where not computed
  double rms_right_px = -1.0;
  double rms_stereo_px = -1.0;
  int corners_left = 0;         // corners detected
  int corners_right = 0;
  int corners_stereo = 0;       // corners seen in both images (ids in common)
  bool used = false;            // in the final stereo calibration
  std::string dropped_reason;   // why not, if not
};

struct StereoCalibrationResult {
  StereoRig rig;                 // rms_reprojection_px = stereo RMS
  double rms_left_px = 0.0;      // mono calibrations, views used
  double rms_right_px = 0.0;
  double rms_stereo_px = 0.0;
  double epipolar_rms_px = 0.0;  // distance of corners to the other view's epipolar line (both ways)
  double epipolar_max_px = 0.0;
  double tilt_spread_deg = 0.0;  // largest angle between board normals of used views (left camera)
  double coverage_left = 0.0;    // fraction of a 10 x 8 grid of image cells holding a used corner
  double coverage_right = 0.0;
  int views_given = 0;
  int views_used = 0;            // in the stereo step
  int views_used_left = 0;       // in the mono steps (views with the board in one camera count)
  int views_used_right = 0;
  // Intrinsics refined with the extrinsics by stereoCalibrate: only when no view was seen by one
  // camera alone and no corner of a stereo view by one camera alone (those constrain the intrinsics
  // outside the stereo overlap; they are then kept from the mono step and only R, T are estimated).
  bool intrinsics_refined_in_stereo = false;
  // Standard deviations of the mono estimates (cv::calibrateCamera): fx fy cx cy k1 k2 p1 p2 k3.
  std::vector<double> left_intrinsics_std;
  std::vector<double> right_intrinsics_std;
  std::vector<CalibrationViewReport> views;
};

// Refuses what cannot calibrate.
class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// image_size: of both cameras (the sequence's). Throws CalibrationError with the reason.
StereoCalibrationResult CalibrateStereo(const std::vector<StereoBoardView>& views,
                                        const CalibrationTarget& target, cv::Size image_size,
                                        const StereoCalibrationOptions& options = {},
                                        const CalibrationProgress& progress = {});

}  // namespace nir
