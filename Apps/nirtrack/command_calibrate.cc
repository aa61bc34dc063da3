// nirtrack calibrate: stereo calibration from a checkerboard or ChArUco sequence (docs/interfaces.md,
// docs/calibration.md). Zhang per camera, then the pair seeded by those results; ChArUco corners
// (ArUco markers: Garrido-Jurado et al. 2014; OpenCV's ChArUco detection) matched between views by id.
#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "Calibration/calibration_target.h"
#include "Calibration/stereo_calibration.h"
#include "Geometry/triangulation.h"
#include "Sequence/sequence_folder.h"
#include "Sequence/sequence_messages.h"
#include "command_registry.h"

namespace {

struct CalibrateArguments {
  std::string input;
  std::string board;
  std::string out;
  std::string detector = "classic";
  std::string truth;
  bool json = false;
  nir::StereoCalibrationOptions options;
};

std::shared_ptr<spdlog::logger> ProgressLogger() {
  auto logger = spdlog::get("calibrate");
  if (!logger) {
    logger = spdlog::stderr_color_mt("calibrate");
    logger->set_pattern("[%H:%M:%S] %v");
  }
  return logger;
}

nlohmann::json Vector(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// Differences of a calibrated rig from a known one (simulated sequences carry theirs).
nlohmann::json CompareRigs(const nir::StereoRig& estimate, const nir::StereoRig& truth) {
  nlohmann::json out;
  const auto camera = [](const nir::CameraModel& e, const nir::CameraModel& t) {
    nlohmann::json c = {{"fx", e.fx() - t.fx()},
                        {"fy", e.fy() - t.fy()},
                        {"cx", e.camera_matrix()(0, 2) - t.camera_matrix()(0, 2)},
                        {"cy", e.camera_matrix()(1, 2) - t.camera_matrix()(1, 2)}};
    std::vector<double> d;
    for (int i = 0; i < 5; ++i) d.push_back(e.distortion()[i] - t.distortion()[i]);
    c["distortion"] = d;
    return c;
  };
  out["left"] = camera(estimate.left, truth.left);
  out["right"] = camera(estimate.right, truth.right);
  out["translation_mm"] =
      (estimate.right_from_left.translation() - truth.right_from_left.translation()).norm();
  out["rotation_deg"] =
      Eigen::AngleAxisd(estimate.right_from_left.linear() *
                        truth.right_from_left.linear().transpose())
          .angle() *
      180.0 / M_PI;
  out["baseline_mm"] = estimate.baseline_mm() - truth.baseline_mm();
  // What the tracker will see: points on a grid through the working volume, projected by the true rig
  // and triangulated with the estimate; and 100 mm distances between grid neighbours.
  double sum_point = 0.0, max_point = 0.0, sum_distance = 0.0, max_distance = 0.0;
  int points = 0, distances = 0;
  for (double z = 1200.0; z <= 1800.0; z += 200.0) {
    for (double y = -200.0; y <= 200.0; y += 100.0) {
      std::optional<Eigen::Vector3d> previous;
      for (double x = -300.0; x <= 500.0; x += 100.0) {
        const Eigen::Vector3d point(x, y, z);
        const auto left = truth.left.Project(point);
        const auto right = truth.right.Project(truth.right_from_left * point);
        const auto left_n = left ? estimate.left.PixelToNormalized(*left) : std::nullopt;
        const auto right_n = right ? estimate.right.PixelToNormalized(*right) : std::nullopt;
        if (!left_n || !right_n) {
          previous.reset();
          continue;
        }
        const Eigen::Vector3d measured = nir::Triangulate(*left_n, *right_n, estimate.right_from_left,
                                                          nir::TriangulationMethod::kOptimal)
                                             .point_left;
        const double error = (measured - point).norm();
        sum_point += error * error;
        max_point = std::max(max_point, error);
        ++points;
        if (previous) {
          const double distance_error = std::abs((measured - *previous).norm() - 100.0);
          sum_distance += distance_error * distance_error;
          max_distance = std::max(max_distance, distance_error);
          ++distances;
        }
        previous = measured;
      }
    }
  }
  out["triangulation"] = {{"points", points},
                          {"rms_mm", std::sqrt(sum_point / std::max(points, 1))},
                          {"max_mm", max_point},
                          {"distance_100mm_rms_mm", std::sqrt(sum_distance / std::max(distances, 1))},
                          {"distance_100mm_max_mm", max_distance}};
  return out;
}

int RunCalibrate(const CalibrateArguments& args) {
  const nir::CalibrationTarget target = nir::ParseCalibrationTarget(args.board);
  const nir::CornerDetector detector =
      args.detector == "sb" ? nir::CornerDetector::kSectorBased : nir::CornerDetector::kClassic;
  const nir::SequenceReader sequence(args.input);
  if (sequence.size() == 0) throw std::runtime_error(nir::NoFramesMessage(args.input));
  auto logger = ProgressLogger();
  const auto progress = [&](const std::string& message) { logger->info("{}", message); };
  const std::vector<nir::StereoBoardView> views =
      nir::DetectStereoBoardViews(sequence, target, detector, progress);
  const nir::StereoFrame first = sequence.Read(0);
  const nir::StereoCalibrationResult result = nir::CalibrateStereo(
      views, target, cv::Size(first.left.cols, first.left.rows), args.options, progress);
  nir::SaveRig(result.rig, args.out);
  logger->info("wrote {}", args.out);

  nlohmann::json comparison;
  if (!args.truth.empty()) comparison = CompareRigs(result.rig, nir::LoadRig(args.truth));

  if (args.json) {
    nlohmann::json out = {{"rig", args.out},
                          {"board", target.ToString()},
                          {"views_given", result.views_given},
                          {"views_used", result.views_used},
                          {"views_used_left", result.views_used_left},
                          {"views_used_right", result.views_used_right},
                          {"intrinsics_refined_in_stereo", result.intrinsics_refined_in_stereo},
                          {"rms_left_px", result.rms_left_px},
                          {"rms_right_px", result.rms_right_px},
                          {"rms_stereo_px", result.rms_stereo_px},
                          {"epipolar_rms_px", result.epipolar_rms_px},
                          {"epipolar_max_px", result.epipolar_max_px},
                          {"tilt_spread_deg", result.tilt_spread_deg},
                          {"coverage_left", result.coverage_left},
                          {"coverage_right", result.coverage_right},
                          {"baseline_mm", result.rig.baseline_mm()},
                          {"T", Vector(result.rig.right_from_left.translation())}};
    nlohmann::json per_view = nlohmann::json::array();
    for (const auto& view : result.views) {
      nlohmann::json v = {{"name", view.name},
                          {"found_left", view.found_left},
                          {"found_right", view.found_right},
                          {"corners_left", view.corners_left},
                          {"corners_right", view.corners_right},
                          {"corners_stereo", view.corners_stereo},
                          {"used", view.used}};
      if (view.rms_left_px >= 0) v["rms_left_px"] = view.rms_left_px;
      if (view.rms_right_px >= 0) v["rms_right_px"] = view.rms_right_px;
      if (view.rms_stereo_px >= 0) v["rms_stereo_px"] = view.rms_stereo_px;
      if (!view.dropped_reason.empty()) v["dropped_reason"] = view.dropped_reason;
      per_view.push_back(v);
    }
    out["views"] = per_view;
    if (!comparison.is_null()) out["versus_truth"] = comparison;
    std::cout << out.dump() << "\n";
    return 0;
  }
  // Found: "yes"/"no" for a checkerboard; for ChArUco the number of corners (in both images: "pair").
  const bool charuco = target.is_charuco();
  std::cout << fmt::format("{:<12} {:>5} {:>5} {}{:>9} {:>9} {:>10}  {}\n", "view", "left", "right",
                           charuco ? " pair " : "", "rms_l_px", "rms_r_px", "stereo_px", "status");
  const auto number = [](double v) { return v >= 0 ? fmt::format("{:.3f}", v) : std::string("-"); };
  const auto found = [&](bool usable, int corners) {
    return charuco ? std::to_string(corners) : std::string(usable ? "yes" : "no");
  };
  for (const auto& view : result.views) {
    std::cout << fmt::format("{:<12} {:>5} {:>5} {}{:>9} {:>9} {:>10}  {}\n", view.name,
                             found(view.found_left, view.corners_left),
                             found(view.found_right, view.corners_right),
                             charuco ? fmt::format("{:>5} ", view.corners_stereo) : "",
                             number(view.rms_left_px), number(view.rms_right_px),
                             number(view.rms_stereo_px),
                             view.used ? "used" : "dropped: " + view.dropped_reason);
  }
  std::cout << fmt::format(
      "views {} used of {} (left camera {}, right camera {}); intrinsics {}\n", result.views_used,
      result.views_given, result.views_used_left, result.views_used_right,
      result.intrinsics_refined_in_stereo ? "refined with the pair" : "from the mono step");
  std::cout << fmt::format(
      "reprojection RMS left {:.3f} px, right {:.3f} px, stereo {:.3f} px\n", result.rms_left_px,
      result.rms_right_px, result.rms_stereo_px);
  std::cout << fmt::format("epipolar error RMS {:.3f} px, max {:.3f} px\n", result.epipolar_rms_px,
                           result.epipolar_max_px);
  std::cout << fmt::format(
      "board tilt spread {:.1f} deg; image coverage left {:.0f} %, right {:.0f} %\n",
      result.tilt_spread_deg, 100 * result.coverage_left, 100 * result.coverage_right);
  const Eigen::Vector3d t = result.rig.right_from_left.translation();
  std::cout << fmt::format("baseline {:.3f} mm, T = [{:.3f}, {:.3f}, {:.3f}] mm; wrote {}\n",
                           result.rig.baseline_mm(), t.x(), t.y(), t.z(), args.out);
  if (!comparison.is_null()) {
    std::cout << fmt::format(
        "versus {}: T off by {:.3f} mm, R off by {:.4f} deg; fx off by {:.2f} / {:.2f} px\n",
        args.truth, comparison["translation_mm"].get<double>(),
        comparison["rotation_deg"].get<double>(), comparison["left"]["fx"].get<double>(),
        comparison["right"]["fx"].get<double>());
    const auto& tri = comparison["triangulation"];
    std::cout << fmt::format(
        "  {} points in 1.2-1.8 m triangulated with it: RMS {:.3f} mm, max {:.3f} mm; 100 mm "
        "distances RMS {:.4f} mm, max {:.4f} mm\n",
        tri["points"].get<int>(), tri["rms_mm"].get<double>(), tri["max_mm"].get<double>(),
        tri["distance_100mm_rms_mm"].get<double>(), tri["distance_100mm_max_mm"].get<double>());
  }
  return 0;
}

}  // namespace

NIR_REGISTER_COMMAND(calibrate, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<CalibrateArguments>();
  app.description(
      "Stereo calibration (Zhang per camera, then the pair) from a checkerboard or ChArUco image "
      "sequence; writes the rig file");
  app.add_option("--input", args->input, "Sequence folder with left/ and right/ board images")
      ->required();
  app.add_option("--board", args->board,
                 "checkerboard:COLSxROWS:SQUARE_MM (inner corners, square side in mm) or "
                 "charuco:SQUARESXxSQUARESY:SQUARE_MM:MARKER_MM[:DICT] (squares; DICT an OpenCV "
                 "dictionary, default DICT_4X4_50)")
      ->required();
  app.add_option("--out", args->out, "Rig file to write (rig.yml, or .json)")->required();
  app.add_option("--detector", args->detector,
                 "Checkerboards: classic (findChessboardCorners + cornerSubPix) | sb "
                 "(findChessboardCornersSB); ChArUco boards always use the aruco detector")
      ->capture_default_str()
      ->check(CLI::IsMember({"classic", "sb"}));
  app.add_option("--min-views", args->options.min_views, "Fewest usable views accepted")
      ->capture_default_str();
  app.add_option("--min-corners", args->options.min_corners,
                 "ChArUco: fewest corners a view must show in an image (and in both, for the pair)")
      ->capture_default_str();
  app.add_option("--min-tilt-spread", args->options.min_tilt_spread_deg,
                 "Smallest accepted angle between two board normals, degrees")
      ->capture_default_str();
  app.add_option("--outlier-factor", args->options.outlier_factor,
                 "Drop views whose RMS exceeds this times the median (and the floor)")
      ->capture_default_str();
  app.add_option("--outlier-floor", args->options.outlier_floor_px,
                 "Never drop views below this RMS, px")
      ->capture_default_str();
  app.add_option("--truth", args->truth,
                 "A known rig file to compare the result with (e.g. a simulated sequence's rig.yml)");
  app.add_flag("--json", args->json, "Print one JSON object with every figure");
  return [args] { return RunCalibrate(*args); };
});
