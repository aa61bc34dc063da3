// Stereo calibration: Zhang, "A flexible new technique for camera calibration", TPAMI 2000, as
// implemented by OpenCV calib3d (calibrateCamera, stereoCalibrate); sub-pixel corners by Duda & Frese,
// "Accurate detection and localization of checkerboard corners for calibration", BMVC 2018
// (findChessboardCornersSB) or Harris-style refinement (cornerSubPix). Epipolar distance: Hartley &
// Zisserman, "Multiple View Geometry" (2nd ed.), sec. 9.6 and 11.4.3. ChArUco corners (ArUco markers:
// Garrido-Jurado et al., Pattern Recognition 2014; OpenCV's ChArUco tutorial) are matched between the
// views by id. See stereo_calibration.h.
#include "Calibration/stereo_calibration.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "Calibration/charuco_detection.h"
#include "Sequence/sequence_folder.h"

namespace nir {
namespace {

std::string Format(double value, int precision = 3) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(precision);
  out << value;
  return out.str();
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

std::string TodayIso() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char buffer[16];
  std::strftime(buffer, sizeof(buffer), "%Y-%m-%d", &utc);
  return buffer;
}

// The corners of one view in one camera: points and their corner ids (indices into ObjectPoints()),
// ascending for ChArUco, 0..n-1 for a checkerboard.
struct Corners {
  std::vector<cv::Point2f> points;
  std::vector<int> ids;
};

std::vector<cv::Point3f> ObjectPointsOf(const std::vector<cv::Point3f>& object,
                                        const std::vector<int>& ids) {
  std::vector<cv::Point3f> points;
  points.reserve(ids.size());
  for (int id : ids) points.push_back(object[id]);
  return points;
}

// Points of `corners` at `ids` (a subset of corners.ids, both ascending).
std::vector<cv::Point2f> PointsAt(const Corners& corners, const std::vector<int>& ids) {
  std::vector<cv::Point2f> points;
  points.reserve(ids.size());
  std::size_t k = 0;
  for (int id : ids) {
    while (corners.ids[k] != id) ++k;
    points.push_back(corners.points[k]);
  }
  return points;
}

std::vector<int> CommonIds(const std::vector<int>& a, const std::vector<int>& b) {
  std::vector<int> common;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(common));
  return common;
}

// Why a ChArUco corner set cannot pose the board ("" if it can): too few corners, or all of them near
// one line (the smaller principal spread of their board positions under 0.4 square).
std::string CharucoCornersProblem(const std::vector<int>& ids, const std::vector<cv::Point3f>& object,
                                  const CalibrationTarget& target, int min_corners) {
  if (static_cast<int>(ids.size()) < min_corners) {
    return std::to_string(ids.size()) + " ChArUco corners, at least " + std::to_string(min_corners) +
           " needed";
  }
  double mx = 0, my = 0;
  for (int id : ids) {
    mx += object[id].x;
    my += object[id].y;
  }
  mx /= ids.size();
  my /= ids.size();
  double sxx = 0, syy = 0, sxy = 0;
  for (int id : ids) {
    const double dx = object[id].x - mx, dy = object[id].y - my;
    sxx += dx * dx;
    syy += dy * dy;
    sxy += dx * dy;
  }
  sxx /= ids.size();
  syy /= ids.size();
  sxy /= ids.size();
  const double smallest =
      0.5 * (sxx + syy) - std::sqrt(0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy);
  if (std::sqrt(std::max(smallest, 0.0)) < 0.4 * target.square_mm) {
    return std::to_string(ids.size()) + " ChArUco corners, all near one line";
  }
  return "";
}

// Mono calibration of one camera from the views selected in `indices`; on return `indices` holds the
// views kept after outlier rejection, and dropped views have their report updated.
struct MonoResult {
  cv::Mat camera_matrix, distortion;
  double rms_px = 0.0;
  std::vector<double> intrinsics_std;
  std::vector<cv::Mat> rotations;  // per kept view, board -> camera (Rodrigues)
};

MonoResult CalibrateMono(const std::string& side, const std::vector<Corners>& corners,
                         std::vector<int>* indices, const CalibrationTarget& target,
                         cv::Size image_size, const StereoCalibrationOptions& options,
                         std::vector<CalibrationViewReport>* reports, bool is_left,
                         const CalibrationProgress& progress) {
  const std::vector<cv::Point3f> object = target.ObjectPoints();
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                  options.max_iterations, 1e-9);
  MonoResult result;
  // Views that show only part of the board (ChArUco) may lie in the image corners, where a strong
  // lens (the paper's right one, k3 = -10.3) bends the corners most: there Zhang's closed-form start,
  // which ignores distortion, can lead the refinement into a local minimum (measured: RMS 0.52 px,
  // k3 -16.2, on exactly projected corners, one view at 2.9 px). When enough views show the whole
  // board, the camera is first calibrated from those, and every later round starts from that.
  cv::Mat seed_camera, seed_distortion;
  {
    std::vector<std::vector<cv::Point3f>> object_points;
    std::vector<std::vector<cv::Point2f>> image_points;
    for (int i : *indices) {
      if (corners[i].ids.size() != object.size()) continue;
      object_points.push_back(object);
      image_points.push_back(corners[i].points);
    }
    if (static_cast<int>(object_points.size()) >= options.min_views &&
        object_points.size() < indices->size()) {
      if (progress) {
        progress(side + " camera: starting from the " + std::to_string(object_points.size()) +
                 " views that show the whole board");
      }
      std::vector<cv::Mat> rvecs, tvecs;
      try {
        const double rms = cv::calibrateCamera(object_points, image_points, image_size, seed_camera,
                                               seed_distortion, rvecs, tvecs, 0, criteria);
        if (!std::isfinite(rms) || !cv::checkRange(seed_camera) || !cv::checkRange(seed_distortion)) {
          seed_camera = cv::Mat();
        }
      } catch (const cv::Exception&) {
        seed_camera = cv::Mat();  // the views together may still calibrate
      }
    }
  }
  for (int round = 0;; ++round) {
    if (static_cast<int>(indices->size()) < options.min_views) {
      throw CalibrationError(side + " camera: " + std::to_string(indices->size()) +
                             " usable views, at least " + std::to_string(options.min_views) +
                             " needed");
    }
    std::vector<std::vector<cv::Point3f>> object_points;
    std::vector<std::vector<cv::Point2f>> image_points;
    for (int i : *indices) {
      object_points.push_back(ObjectPointsOf(object, corners[i].ids));
      image_points.push_back(corners[i].points);
    }
    std::vector<cv::Mat> rvecs, tvecs;
    cv::Mat std_intrinsics, std_extrinsics, per_view;
    result.camera_matrix = seed_camera.empty() ? cv::Mat() : seed_camera.clone();
    result.distortion = seed_camera.empty() ? cv::Mat() : seed_distortion.clone();
    const int flags = seed_camera.empty() ? 0 : cv::CALIB_USE_INTRINSIC_GUESS;
    if (progress) {
      progress(side + " camera: Zhang calibration from " + std::to_string(indices->size()) +
               " views");
    }
    try {
      result.rms_px = cv::calibrateCamera(object_points, image_points, image_size,
                                          result.camera_matrix, result.distortion, rvecs, tvecs,
                                          std_intrinsics, std_extrinsics, per_view, flags, criteria);
    } catch (const cv::Exception& e) {
      throw CalibrationError(side + " camera: Zhang calibration failed (" + e.err +
                             "): the board orientations are probably too alike (parallel planes)");
    }
    if (!std::isfinite(result.rms_px) || !cv::checkRange(result.camera_matrix) ||
        !cv::checkRange(result.distortion)) {
      throw CalibrationError(side + " camera: Zhang calibration diverged: the board orientations "
                             "are probably too alike (parallel planes)");
    }
    std::vector<double> errors(per_view.begin<double>(), per_view.end<double>());
    for (std::size_t k = 0; k < indices->size(); ++k) {
      auto& report = (*reports)[(*indices)[k]];
      (is_left ? report.rms_left_px : report.rms_right_px) = errors[k];
    }
    const double median = Median(errors);
    const double limit = std::max(options.outlier_factor * median, options.outlier_floor_px);
    std::vector<int> kept;
    std::vector<cv::Mat> kept_rotations;
    for (std::size_t k = 0; k < indices->size(); ++k) {
      if (errors[k] > limit && round < 3) {
        auto& report = (*reports)[(*indices)[k]];
        report.dropped_reason = side + " reprojection RMS " + Format(errors[k]) + " px > " +
                                Format(limit) + " px (" + Format(options.outlier_factor, 1) +
                                " x median " + Format(median) + " px)";
        if (progress) progress("dropped view " + report.name + ": " + report.dropped_reason);
      } else {
        kept.push_back((*indices)[k]);
        kept_rotations.push_back(rvecs[k]);
      }
    }
    result.intrinsics_std.clear();
    for (int k = 0; k < 9 && k < std_intrinsics.rows; ++k) {
      result.intrinsics_std.push_back(std_intrinsics.at<double>(k));
    }
    if (kept.size() == indices->size()) {
      result.rotations = kept_rotations;
      return result;
    }
    *indices = kept;
  }
}

Eigen::Vector2d Undistorted(const cv::Point2f& pixel, const cv::Mat& k, const cv::Mat& d) {
  std::vector<cv::Point2f> in{pixel}, out;
  cv::undistortPoints(in, out, k, d, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12));
  return {out[0].x, out[0].y};
}

double Coverage(const std::vector<std::vector<cv::Point2f>>& views, cv::Size size) {
  constexpr int kCols = 10, kRows = 8;
  std::vector<bool> hit(kCols * kRows, false);
  for (const auto& view : views) {
    for (const auto& p : view) {
      const int c = std::clamp(static_cast<int>(p.x / size.width * kCols), 0, kCols - 1);
      const int r = std::clamp(static_cast<int>(p.y / size.height * kRows), 0, kRows - 1);
      hit[r * kCols + c] = true;
    }
  }
  return static_cast<double>(std::count(hit.begin(), hit.end(), true)) / hit.size();
}

// Step 0 of CalibrateStereo: each view's corners sorted by what can use them. left[i] / right[i] hold a
// camera's corners of view i (empty where that camera cannot use the view); common[i] the ids seen in
// both images where the pair can use it.
struct UsableCorners {
  std::vector<Corners> left, right;
  std::vector<std::vector<int>> common;
  std::vector<int> left_indices, right_indices;  // views each camera can use
  int both = 0;                                  // views the pair can use
};

UsableCorners SortCorners(const std::vector<StereoBoardView>& views, const CalibrationTarget& target,
                          const StereoCalibrationOptions& options, const CalibrationProgress& progress,
                          std::vector<CalibrationViewReport>* reports) {
  const std::vector<cv::Point3f> object = target.ObjectPoints();
  const std::size_t corner_count = object.size();
  const bool charuco = target.is_charuco();
  std::vector<int> all_ids(corner_count);
  std::iota(all_ids.begin(), all_ids.end(), 0);
  UsableCorners u;
  u.left.resize(views.size());
  u.right.resize(views.size());
  u.common.resize(views.size());
  // Why one side's corners cannot be used ("" if they can).
  const auto side_problem = [&](const std::vector<cv::Point2f>& points, const std::vector<int>& ids,
                                const std::string& where) -> std::string {
    if (!charuco) return points.size() == corner_count ? "" : "board not found in the " + where;
    if (ids.size() != points.size()) {
      throw std::invalid_argument(where + ": " + std::to_string(points.size()) + " corners but " +
                                  std::to_string(ids.size()) + " ids");
    }
    for (std::size_t k = 0; k < ids.size(); ++k) {
      if (ids[k] < 0 || ids[k] >= static_cast<int>(corner_count) || (k > 0 && ids[k] <= ids[k - 1])) {
        throw std::invalid_argument(where + ": ChArUco corner ids must be ascending, 0.." +
                                    std::to_string(corner_count - 1));
      }
    }
    const std::string problem = CharucoCornersProblem(ids, object, target, options.min_corners);
    return problem.empty() ? "" : where + ": " + problem;
  };
  for (std::size_t i = 0; i < views.size(); ++i) {
    CalibrationViewReport report;
    report.name = views[i].name;
    report.corners_left = static_cast<int>(views[i].left.size());
    report.corners_right = static_cast<int>(views[i].right.size());
    const std::string left_problem = side_problem(views[i].left, views[i].left_ids, "left image");
    const std::string right_problem = side_problem(views[i].right, views[i].right_ids, "right image");
    report.found_left = left_problem.empty();
    report.found_right = right_problem.empty();
    if (report.found_left) {
      u.left[i] = {views[i].left, charuco ? views[i].left_ids : all_ids};
      u.left_indices.push_back(static_cast<int>(i));
    }
    if (report.found_right) {
      u.right[i] = {views[i].right, charuco ? views[i].right_ids : all_ids};
      u.right_indices.push_back(static_cast<int>(i));
    }
    if (!report.found_left || !report.found_right) {
      if (!charuco) {
        report.dropped_reason = std::string("board not found in the ") +
                                (!report.found_left && !report.found_right
                                     ? "left and right images"
                                     : (!report.found_left ? "left image" : "right image"));
      } else {
        report.dropped_reason = left_problem + (left_problem.empty() || right_problem.empty() ? "" : "; ") +
                                right_problem;
      }
    } else {
      u.common[i] = CommonIds(u.left[i].ids, u.right[i].ids);
      report.corners_stereo = static_cast<int>(u.common[i].size());
      const std::string problem =
          charuco ? CharucoCornersProblem(u.common[i], object, target, options.min_corners) : "";
      if (problem.empty()) {
        ++u.both;
      } else {
        report.dropped_reason = "seen in both images: " + problem + " (used for each camera alone)";
        u.common[i].clear();
      }
    }
    if (!report.dropped_reason.empty() && progress) {
      progress("view " + report.name + " not used for the pair: " + report.dropped_reason);
    }
    reports->push_back(report);
  }
  return u;
}

// Identical placements add no constraint: the pair's views that are distinct placements (mean shift
// of the corners two views share > 2 px in the left image; views sharing fewer than 4 corners are
// distinct).
std::vector<int> DistinctPlacements(const UsableCorners& u) {
  std::vector<int> distinct;
  for (std::size_t i = 0; i < u.common.size(); ++i) {
    if (u.common[i].empty()) continue;
    bool is_new = true;
    for (int j : distinct) {
      const std::vector<int> shared = CommonIds(u.left[i].ids, u.left[j].ids);
      if (shared.size() < 4) continue;
      const std::vector<cv::Point2f> a = PointsAt(u.left[i], shared), b = PointsAt(u.left[j], shared);
      double shift = 0.0;
      for (std::size_t c = 0; c < shared.size(); ++c) shift += cv::norm(a[c] - b[c]);
      if (shift / shared.size() < 2.0) {
        is_new = false;
        break;
      }
    }
    if (is_new) distinct.push_back(static_cast<int>(i));
  }
  return distinct;
}

// Views usable for the pair: in both cameras' kept sets, with enough corners in common; and the largest
// angle between their board normals (from the left mono poses), degrees.
std::vector<int> PairViews(const UsableCorners& u, const MonoResult& mono_left, double* tilt_spread_deg) {
  std::vector<int> stereo;
  std::vector<Eigen::Vector3d> normals;
  for (std::size_t k = 0; k < u.left_indices.size(); ++k) {
    const int i = u.left_indices[k];
    if (std::find(u.right_indices.begin(), u.right_indices.end(), i) == u.right_indices.end()) continue;
    if (u.common[i].empty()) continue;
    stereo.push_back(i);
    cv::Mat rotation;
    cv::Rodrigues(mono_left.rotations[k], rotation);
    normals.emplace_back(rotation.at<double>(0, 2), rotation.at<double>(1, 2),
                         rotation.at<double>(2, 2));
  }
  double spread = 0.0;
  for (std::size_t a = 0; a < normals.size(); ++a) {
    for (std::size_t b = a + 1; b < normals.size(); ++b) {
      spread = std::max(spread, std::acos(std::clamp(normals[a].dot(normals[b]), -1.0, 1.0)));
    }
  }
  *tilt_spread_deg = spread * 180.0 / M_PI;
  return stereo;
}

// The pair's corners per view: those seen in both images (a checkerboard's are all of them), the
// right view's order aligned with the left's (a checkerboard may be read from either end; ChArUco
// corners are matched by id).
struct PairCorners {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> left, right;
  bool every_corner_in_pair = true;  // no corner of a pair view seen by one camera alone
};

PairCorners PairCornersOf(const std::vector<int>& stereo, const std::vector<cv::Point3f>& object, bool charuco,
                          UsableCorners* u) {
  if (!charuco) {
    for (int i : stereo) {
      const cv::Point2f dl = u->left[i].points.back() - u->left[i].points.front();
      const cv::Point2f dr = u->right[i].points.back() - u->right[i].points.front();
      if (dl.dot(dr) < 0.f) std::reverse(u->right[i].points.begin(), u->right[i].points.end());
    }
  }
  PairCorners pair;
  pair.object.resize(u->common.size());
  pair.left.resize(u->common.size());
  pair.right.resize(u->common.size());
  for (int i : stereo) {
    pair.object[i] = ObjectPointsOf(object, u->common[i]);
    pair.left[i] = PointsAt(u->left[i], u->common[i]);
    pair.right[i] = PointsAt(u->right[i], u->common[i]);
    pair.every_corner_in_pair = pair.every_corner_in_pair && u->common[i].size() == u->left[i].ids.size() &&
                                u->common[i].size() == u->right[i].ids.size();
  }
  return pair;
}

// Step 2: the pair, seeded by the mono results: extrinsics with intrinsics fixed, then all together
// (when nothing outside the overlap constrains the intrinsics); views whose stereo RMS is an outlier
// are dropped and the pair calibrated again (at most three rounds). On return `stereo` holds the views
// used; result's stereo RMS, per-view RMS and drop reasons are filled in.
struct PairCalibration {
  cv::Mat k1, d1, k2, d2, r, t;
};

PairCalibration CalibratePair(const PairCorners& pair, const UsableCorners& u, const MonoResult& mono_left,
                              const MonoResult& mono_right, cv::Size image_size,
                              const StereoCalibrationOptions& options, const CalibrationProgress& progress,
                              std::vector<int>* stereo_views, StereoCalibrationResult* result) {
  std::vector<int>& stereo = *stereo_views;
  PairCalibration c;
  c.k1 = mono_left.camera_matrix.clone();
  c.d1 = mono_left.distortion.clone();
  c.k2 = mono_right.camera_matrix.clone();
  c.d2 = mono_right.distortion.clone();
  cv::Mat e, f, per_view;
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                  options.max_iterations, 1e-9);
  for (int round = 0;; ++round) {
    if (static_cast<int>(stereo.size()) < options.min_views) {
      throw CalibrationError(std::to_string(stereo.size()) +
                             " views left after dropping stereo outliers; at least " +
                             std::to_string(options.min_views) + " needed");
    }
    std::vector<std::vector<cv::Point3f>> object_points;
    std::vector<std::vector<cv::Point2f>> left_points, right_points;
    for (int i : stereo) {
      object_points.push_back(pair.object[i]);
      left_points.push_back(pair.left[i]);
      right_points.push_back(pair.right[i]);
    }
    if (progress) progress("stereo: calibrating the pair from " + std::to_string(stereo.size()) +
                           " views");
    c.k1 = mono_left.camera_matrix.clone();
    c.d1 = mono_left.distortion.clone();
    c.k2 = mono_right.camera_matrix.clone();
    c.d2 = mono_right.distortion.clone();
    result->rms_stereo_px =
        cv::stereoCalibrate(object_points, left_points, right_points, c.k1, c.d1, c.k2, c.d2, image_size, c.r,
                            c.t, e, f, per_view, cv::CALIB_FIX_INTRINSIC, criteria);
    // Views, or corners, seen by one camera only constrain its intrinsics where the stereo overlap
    // does not reach; refining the intrinsics on the stereo corners alone would discard that.
    result->intrinsics_refined_in_stereo = u.left_indices.size() <= stereo.size() &&
                                           u.right_indices.size() <= stereo.size() &&
                                           pair.every_corner_in_pair;
    if (result->intrinsics_refined_in_stereo) {
      result->rms_stereo_px = cv::stereoCalibrate(
          object_points, left_points, right_points, c.k1, c.d1, c.k2, c.d2, image_size, c.r, c.t, e, f,
          per_view, cv::CALIB_USE_INTRINSIC_GUESS | cv::CALIB_USE_EXTRINSIC_GUESS, criteria);
    }
    std::vector<double> errors;
    for (int k = 0; k < per_view.rows; ++k) {
      const double el = per_view.at<double>(k, 0), er = per_view.at<double>(k, 1);
      errors.push_back(std::sqrt(0.5 * (el * el + er * er)));
      result->views[stereo[k]].rms_stereo_px = errors.back();
    }
    const double median = Median(errors);
    const double limit = std::max(options.outlier_factor * median, options.outlier_floor_px);
    std::vector<int> kept;
    for (std::size_t k = 0; k < stereo.size(); ++k) {
      if (errors[k] > limit && round < 3) {
        auto& report = result->views[stereo[k]];
        report.dropped_reason = "stereo reprojection RMS " + Format(errors[k]) + " px > " +
                                Format(limit) + " px";
        if (progress) progress("dropped view " + report.name + ": " + report.dropped_reason);
      } else {
        kept.push_back(stereo[k]);
      }
    }
    if (kept.size() == stereo.size()) break;
    stereo = kept;
  }
  return c;
}

// Epipolar error of the used corners, in pixels of the camera whose line it is (Hartley & Zisserman
// sec. 9.6): RMS and largest distance, both ways.
void EpipolarError(const std::vector<int>& stereo, const PairCorners& pair, const PairCalibration& c,
                   const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation, double* rms_px,
                   double* max_px) {
  Eigen::Matrix3d skew;
  skew << 0, -translation.z(), translation.y(), translation.z(), 0, -translation.x(),
      -translation.y(), translation.x(), 0;
  const Eigen::Matrix3d essential = skew * rotation;
  const double focal_left = 0.5 * (c.k1.at<double>(0, 0) + c.k1.at<double>(1, 1));
  const double focal_right = 0.5 * (c.k2.at<double>(0, 0) + c.k2.at<double>(1, 1));
  double sum_squares = 0.0;
  int count = 0;
  for (int i : stereo) {
    for (std::size_t k = 0; k < pair.left[i].size(); ++k) {
      const Eigen::Vector3d xl = Undistorted(pair.left[i][k], c.k1, c.d1).homogeneous();
      const Eigen::Vector3d xr = Undistorted(pair.right[i][k], c.k2, c.d2).homogeneous();
      const Eigen::Vector3d line_right = essential * xl;
      const Eigen::Vector3d line_left = essential.transpose() * xr;
      const double algebraic = xr.dot(line_right);
      const double dr = std::abs(algebraic) / line_right.head<2>().norm() * focal_right;
      const double dl = std::abs(algebraic) / line_left.head<2>().norm() * focal_left;
      sum_squares += dr * dr + dl * dl;
      count += 2;
      *max_px = std::max({*max_px, dr, dl});
    }
  }
  *rms_px = std::sqrt(sum_squares / std::max(count, 1));
}

}  // namespace

std::vector<cv::Point2f> DetectCheckerboardCorners(const cv::Mat& image,
                                                   const CalibrationTarget& target,
                                                   CornerDetector detector) {
  if (target.is_charuco()) {
    throw std::invalid_argument("DetectCheckerboardCorners: " + target.ToString() +
                                " is a ChArUco board (use CharucoDetector)");
  }
  cv::Mat gray = image;
  if (image.depth() == CV_16U) {
    double max_value = 0.0;
    cv::minMaxLoc(image, nullptr, &max_value);
    image.convertTo(gray, CV_8U, max_value > 0 ? 255.0 / max_value : 1.0);
  } else if (image.type() != CV_8UC1) {
    throw std::invalid_argument("checkerboard detection needs an 8- or 16-bit mono image");
  }
  std::vector<cv::Point2f> corners;
  bool found = false;
  if (detector == CornerDetector::kSectorBased) {
    // No CALIB_CB_NORMALIZE_IMAGE: histogram equalisation of a board on a dark NIR background hides
    // it. CALIB_CB_ACCURACY (4x the time) did not improve the corners on rendered boards.
    found = cv::findChessboardCornersSB(gray, target.pattern_size(), corners, 0);
  } else {
    // Quads are found on a half-size image, where OpenCV's dilation search stays fast (at full size
    // it took up to 40 s on some renders), then the corners are refined at full resolution.
    cv::Mat half;
    cv::resize(gray, half, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
    for (int flags : {cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_FAST_CHECK,
                      cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE |
                          cv::CALIB_CB_FAST_CHECK}) {
      found = cv::findChessboardCorners(half, target.pattern_size(), corners, flags);
      if (found) break;
    }
    if (!found) {  // the sector-based detector as a fallback, at full size
      found = cv::findChessboardCornersSB(gray, target.pattern_size(), corners, 0);
      if (found) {
        for (auto& p : corners) p = (p - cv::Point2f(0.5f, 0.5f)) * 0.5f;  // back to half-size
      }
    }
    if (found) {
      // Half-size pixel centres (i, j) sit at full-size (2i + 0.5, 2j + 0.5).
      for (auto& p : corners) p = p * 2.f + cv::Point2f(0.5f, 0.5f);
      // Window: a third of the smallest square side in the image, 2..10 px half-width.
      float side = std::numeric_limits<float>::max();
      for (int j = 0; j < target.inner_rows; ++j) {
        for (int i = 0; i + 1 < target.inner_cols; ++i) {
          const int k = j * target.inner_cols + i;
          side = std::min(side, static_cast<float>(cv::norm(corners[k + 1] - corners[k])));
        }
      }
      const int half_window = std::clamp(static_cast<int>(side / 3.f), 2, 10);
      cv::cornerSubPix(gray, corners, cv::Size(half_window, half_window), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-4));
    }
  }
  const std::size_t expected = static_cast<std::size_t>(target.inner_cols) * target.inner_rows;
  if (!found || corners.size() != expected) return {};
  // Canonical order: the first corner is the upper-left end of the board's diagonal, so that the
  // two views of a stereo pair usually agree (CalibrateStereo re-checks).
  const cv::Point2f diagonal = corners.back() - corners.front();
  if (diagonal.x + diagonal.y < 0.f) std::reverse(corners.begin(), corners.end());
  return corners;
}

StereoBoardView DetectStereoBoardView(const StereoFrame& frame, const CalibrationTarget& target,
                                      CornerDetector detector) {
  StereoBoardView view;
  view.name = frame.name;
  if (target.is_charuco()) {
    const CharucoDetector charuco(target);
    DetectedCorners left = charuco.Detect(frame.left);
    DetectedCorners right = charuco.Detect(frame.right);
    view.left = std::move(left.points);
    view.left_ids = std::move(left.ids);
    view.right = std::move(right.points);
    view.right_ids = std::move(right.ids);
  } else {
    view.left = DetectCheckerboardCorners(frame.left, target, detector);
    view.right = DetectCheckerboardCorners(frame.right, target, detector);
  }
  return view;
}

std::vector<StereoBoardView> DetectStereoBoardViews(const SequenceReader& sequence,
                                                    const CalibrationTarget& target,
                                                    CornerDetector detector,
                                                    const CalibrationProgress& progress) {
  std::vector<StereoBoardView> views;
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    StereoBoardView view = DetectStereoBoardView(sequence.Read(i), target, detector);
    view.name = sequence.frame_names()[i];
    if (progress) {
      const auto side = [&](const std::vector<cv::Point2f>& corners, const char* name) {
        if (target.is_charuco()) {
          return std::to_string(corners.size()) + " of " + std::to_string(target.corner_count()) +
                 " corners " + name;
        }
        return std::string("board ") + (corners.empty() ? "not found " : "found ") + name;
      };
      progress("frame " + std::to_string(i + 1) + "/" + std::to_string(sequence.size()) + " " +
               view.name + ": " + side(view.left, "left") + ", " + side(view.right, "right"));
    }
    views.push_back(std::move(view));
  }
  return views;
}

StereoCalibrationResult CalibrateStereo(const std::vector<StereoBoardView>& views,
                                        const CalibrationTarget& target, cv::Size image_size,
                                        const StereoCalibrationOptions& options,
                                        const CalibrationProgress& progress) {
  StereoCalibrationResult result;
  result.views_given = static_cast<int>(views.size());
  const bool charuco = target.is_charuco();
  // 0. Which camera, and whether the pair, can use each view; enough distinct placements.
  UsableCorners usable = SortCorners(views, target, options, progress, &result.views);
  const int both = usable.both;
  if (both < options.min_views) {
    throw CalibrationError(
        "only " + std::to_string(both) + " of " + std::to_string(views.size()) +
        (charuco ? " views show at least " + std::to_string(options.min_corners) +
                       " ChArUco corners in both images; at least "
                 : std::string(" views show the whole board in both images; at least ")) +
        std::to_string(options.min_views) + " needed");
  }
  const std::vector<int> distinct = DistinctPlacements(usable);
  if (static_cast<int>(distinct.size()) < options.min_views) {
    throw CalibrationError("views too alike: " + std::to_string(both) +
                           " views show the board in both images but only " +
                           std::to_string(distinct.size()) +
                           " distinct placements (corners moving more than 2 px); at least " +
                           std::to_string(options.min_views) + " needed");
  }

  // 1. Each camera alone (the paper's mono step).
  const MonoResult mono_left = CalibrateMono("left", usable.left, &usable.left_indices, target, image_size,
                                             options, &result.views, true, progress);
  const MonoResult mono_right = CalibrateMono("right", usable.right, &usable.right_indices, target, image_size,
                                              options, &result.views, false, progress);
  result.rms_left_px = mono_left.rms_px;
  result.rms_right_px = mono_right.rms_px;
  result.left_intrinsics_std = mono_left.intrinsics_std;
  result.right_intrinsics_std = mono_right.intrinsics_std;

  // The pair's views and their spread of orientations.
  std::vector<int> stereo = PairViews(usable, mono_left, &result.tilt_spread_deg);
  if (static_cast<int>(stereo.size()) < options.min_views) {
    throw CalibrationError(std::to_string(stereo.size()) +
                           " views usable in both cameras after dropping outliers; at least " +
                           std::to_string(options.min_views) + " needed");
  }
  if (result.tilt_spread_deg < options.min_tilt_spread_deg) {
    throw CalibrationError("board orientations too alike: the largest angle between two board "
                           "normals is " + Format(result.tilt_spread_deg, 1) + " deg, at least " +
                           Format(options.min_tilt_spread_deg, 1) +
                           " needed (tilt the board differently between views)");
  }
  const PairCorners pair = PairCornersOf(stereo, target.ObjectPoints(), charuco, &usable);

  // 2. The pair, seeded by the mono results.
  const PairCalibration calibrated =
      CalibratePair(pair, usable, mono_left, mono_right, image_size, options, progress, &stereo, &result);
  for (int i : stereo) result.views[i].used = true;
  result.views_used = static_cast<int>(stereo.size());
  result.views_used_left = static_cast<int>(usable.left_indices.size());
  result.views_used_right = static_cast<int>(usable.right_indices.size());

  // 3. Quality: epipolar error and image coverage of the used corners.
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation;
  cv::cv2eigen(calibrated.r, rotation);
  cv::cv2eigen(calibrated.t, translation);
  EpipolarError(stereo, pair, calibrated, rotation, translation, &result.epipolar_rms_px, &result.epipolar_max_px);
  std::vector<std::vector<cv::Point2f>> used_left, used_right;
  for (int i : stereo) {
    used_left.push_back(pair.left[i]);
    used_right.push_back(pair.right[i]);
  }
  result.coverage_left = Coverage(used_left, image_size);
  result.coverage_right = Coverage(used_right, image_size);

  // 4. The rig file's form.
  Eigen::Matrix3d camera_left, camera_right;
  cv::cv2eigen(calibrated.k1, camera_left);
  cv::cv2eigen(calibrated.k2, camera_right);
  const std::vector<double> dist_left(calibrated.d1.begin<double>(), calibrated.d1.end<double>());
  const std::vector<double> dist_right(calibrated.d2.begin<double>(), calibrated.d2.end<double>());
  result.rig.left = CameraModel(camera_left, dist_left, image_size.width, image_size.height);
  result.rig.right = CameraModel(camera_right, dist_right, image_size.width, image_size.height);
  result.rig.right_from_left.linear() = NearestRotation(rotation);
  result.rig.right_from_left.translation() = translation;
  result.rig.rms_reprojection_px = result.rms_stereo_px;
  result.rig.calibrated_at = TodayIso();
  return result;
}

}  // namespace nir
