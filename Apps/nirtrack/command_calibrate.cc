// nirtrack calibrate: stereo calibration from a checkerboard or ChArUco sequence (docs/interfaces.md,
// docs/calibration.md). Zhang per camera, then the pair seeded by those results; ChArUco corners
// (ArUco markers: Garrido-Jurado et al. 2014; OpenCV's ChArUco detection) matched between views by id.
// With --refine: no board; the right camera's pose refined from the tools seen in a recorded sequence
// (Calibration/rig_refinement.h), the old rig file kept.
#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include <ctime>
#include <filesystem>

#include "Calibration/calibration_target.h"
#include "Calibration/rig_refinement.h"
#include "Calibration/stereo_calibration.h"
#include "Geometry/triangulation.h"
#include "Sequence/sequence_folder.h"
#include "Sequence/sequence_messages.h"
#include "Session/run_setup.h"
#include "Tracking/frame_processor.h"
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
  bool refine = false;              // --refine: from the tools, with --rig and --tools
  std::string rig;
  std::vector<std::string> tools;
  nir::RigRefinementOptions refinement;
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


std::string TodayUtc() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[16];
  std::strftime(text, sizeof text, "%Y-%m-%d", &utc);
  return text;
}

// Every frame of the sequence tracked with the old rig; the sightings of the tools the recognizer
// matched (whether or not their poses passed the gates: a bumped rig fails many).
std::vector<nir::RefinementFrame> CollectSequenceSightings(const nir::SequenceReader& sequence, const nir::StereoRig& rig,
                                                           const std::vector<nir::ToolDefinition>& tools,
                                                           const nir::RigRefinementOptions& options) {
  nir::FrameProcessor processor(rig, tools);
  std::vector<nir::RefinementFrame> window;
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    const nir::StereoFrame frame = sequence.Read(i);
    nir::ProcessedFrame processed;
    try {
      processed = processor.Process(frame);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("frame {}: {}", frame.name, e.what()));
    }
    nir::RefinementFrame sightings =
        nir::CollectSightings(tools, processed.matches, processed.left, processed.right, options.default_sigma_px);
    sightings.name = frame.name;
    window.push_back(std::move(sightings));
  }
  return window;
}

nlohmann::json RefinementToJson(const nir::RigRefinementResult& r) {
  const auto degrees = [](double rad) { return rad * 180.0 / M_PI; };
  nlohmann::json sigma = nlohmann::json::array();
  for (int i = 0; i < 6; ++i) sigma.push_back(i < 3 ? degrees(std::sqrt(r.covariance(i, i))) : std::sqrt(r.covariance(i, i)));
  std::vector<double> covariance(r.covariance.data(), r.covariance.data() + 36);
  nlohmann::json focal;  // null unless --refine-focal
  if (r.focal.solved || !r.focal.note.empty())
    focal = {{"refined", r.focal.refined}, {"right_change_ppm", r.focal.change * 1e6},
             {"right_sigma_ppm", r.focal.sigma * 1e6}, {"variance_inflation", r.focal.variance_inflation},
             {"point_sigma_mm", r.focal.point_sigma_mm}, {"note", r.focal.note}};
  return {{"accepted", r.accepted}, {"reason", r.reason}, {"solved", r.solved},
          {"frames", r.frames}, {"fit_frames", r.fit_frames}, {"held_out_frames", r.held_out_frames},
          {"markers", r.markers}, {"spread_mm", r.spread_mm}, {"depth_spread_mm", r.depth_spread_mm}, {"focal", focal},
          {"rotation_deg", {degrees(r.update(0)), degrees(r.update(1)), degrees(r.update(2))}},
          {"translation_mm", Vector(r.update.tail<3>())},
          {"sigma", sigma}, {"covariance", covariance}, {"variance_factor", r.variance_factor},
          {"point_sigma_mm", r.point_sigma_mm},
          {"fit_rms_before_px", r.fit_rms_before_px}, {"fit_rms_after_px", r.fit_rms_after_px},
          {"held_out_rms_before_px", r.held_out_rms_before_px}, {"held_out_rms_after_px", r.held_out_rms_after_px},
          {"iterations", r.iterations}, {"seconds", r.seconds}};
}

// calibrate --refine: exit 0 with the new rig written, 1 when the window is refused (nothing written).
int RunRefine(const CalibrateArguments& args) {
  if (args.rig.empty()) throw std::invalid_argument("--refine needs --rig (the rig file to refine)");
  if (!args.board.empty()) throw std::invalid_argument("--refine takes no --board: it refines from the tools");
  namespace fs = std::filesystem;
  std::error_code ec_rig, ec_out, ec_same;
  const fs::path old_path = fs::weakly_canonical(args.rig, ec_rig), new_path = fs::weakly_canonical(args.out, ec_out);
  if ((!ec_rig && !ec_out && old_path == new_path) || fs::equivalent(args.rig, args.out, ec_same))
    throw std::invalid_argument(fmt::format("--out {} is the old rig file: write the refined rig to a new file", args.out));
  const nir::StereoRig rig = nir::LoadRig(args.rig);
  const nir::SequenceReader sequence(args.input);
  if (sequence.size() == 0) throw std::runtime_error(nir::NoFramesMessage(args.input));
  const std::vector<nir::ToolDefinition> tools = nir::ResolveSequenceTools(args.tools, sequence);
  auto logger = ProgressLogger();
  logger->info("tracking {} frames of {} with {}", sequence.size(), args.input, args.rig);
  const std::vector<nir::RefinementFrame> window = CollectSequenceSightings(sequence, rig, tools, args.refinement);
  nir::RigRefinementResult result = nir::RefineRig(rig, tools, window, args.refinement);
  if (result.accepted) {
    result.rig.calibrated_at = TodayUtc();
    nir::SaveRig(result.rig, args.out);
    logger->info("wrote {} (the old rig {} kept)", args.out, args.rig);
  }
  nlohmann::json comparison;
  if (!args.truth.empty() && result.solved) {
    nir::StereoRig proposed = result.focal.refined ? nir::WithRightFocalChange(rig, result.focal.change) : rig;
    proposed.right_from_left = result.proposed_right_from_left;
    comparison = {{"old", CompareRigs(rig, nir::LoadRig(args.truth))}, {"refined", CompareRigs(proposed, nir::LoadRig(args.truth))}};
  }
  if (args.json) {
    nlohmann::json out = RefinementToJson(result);
    out["rig"] = args.rig;
    if (result.accepted) out["out"] = args.out;
    if (!comparison.is_null()) out["versus_truth"] = comparison;
    std::cout << out.dump() << "\n";
  } else {
    std::cout << fmt::format("{} frames with tools in both views ({} fitted, {} held out), {} markers, spread {:.0f} mm\n",
                             result.frames, result.fit_frames, result.held_out_frames, result.markers, result.spread_mm);
    if (result.solved) {
      const auto d = [](double rad) { return rad * 180.0 / M_PI; };
      std::cout << fmt::format(
          "right camera update: rotation [{:.4f}, {:.4f}, {:.4f}] deg (1 sigma {:.4f}, {:.4f}, {:.4f}), translation "
          "[{:.3f}, {:.3f}, {:.3f}] mm (1 sigma {:.3f}, {:.3f}, {:.3f}); adds {:.3f} mm (1 sigma) to a triangulated point\n",
          d(result.update(0)), d(result.update(1)), d(result.update(2)), d(std::sqrt(result.covariance(0, 0))),
          d(std::sqrt(result.covariance(1, 1))), d(std::sqrt(result.covariance(2, 2))), result.update(3), result.update(4),
          result.update(5), std::sqrt(result.covariance(3, 3)), std::sqrt(result.covariance(4, 4)),
          std::sqrt(result.covariance(5, 5)), result.point_sigma_mm);
      if (args.refinement.refine_focal)
        std::cout << (result.focal.solved
                          ? fmt::format("right camera focal length: {:+.0f} ppm (1 sigma {:.0f} ppm, variance inflation {:.0f}){}\n",
                                        result.focal.change * 1e6, result.focal.sigma * 1e6,
                                        result.focal.variance_inflation, result.focal.refined ? "" : "; " + result.focal.note)
                          : result.focal.note + "\n");
      std::cout << fmt::format("reprojection RMS: fitted frames {:.3f} -> {:.3f} px, held-out frames {:.3f} -> {:.3f} px; {} "
                               "iterations, {:.3f} s\n", result.fit_rms_before_px, result.fit_rms_after_px,
                               result.held_out_rms_before_px, result.held_out_rms_after_px, result.iterations, result.seconds);
    }
    if (!comparison.is_null())
      std::cout << fmt::format("versus {}: old rig T off by {:.3f} mm, R off by {:.4f} deg; refined T off by {:.3f} mm, R off "
                               "by {:.4f} deg; 100 mm distances RMS {:.4f} -> {:.4f} mm\n", args.truth,
                               comparison["old"]["translation_mm"].get<double>(), comparison["old"]["rotation_deg"].get<double>(),
                               comparison["refined"]["translation_mm"].get<double>(),
                               comparison["refined"]["rotation_deg"].get<double>(),
                               comparison["old"]["triangulation"]["distance_100mm_rms_mm"].get<double>(),
                               comparison["refined"]["triangulation"]["distance_100mm_rms_mm"].get<double>());
    std::cout << (result.accepted ? fmt::format("{}; wrote {}\n", result.reason, args.out)
                                  : fmt::format("not refined: {}; nothing written\n", result.reason));
  }
  return result.accepted ? 0 : 1;
}

int RunCalibrateCommand(const CalibrateArguments& args) {
  if (args.refine) return RunRefine(args);
  if (args.board.empty()) throw std::invalid_argument("--board is required (or --refine, to refine a rig from tools)");
  if (!args.rig.empty() || !args.tools.empty()) throw std::invalid_argument("--rig and --tools apply to --refine only");
  return RunCalibrate(args);
}

}  // namespace

NIR_REGISTER_COMMAND(calibrate, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<CalibrateArguments>();
  app.description(
      "Stereo calibration (Zhang per camera, then the pair) from a checkerboard or ChArUco image "
      "sequence; writes the rig file. With --refine: the right camera's pose refined from tools seen in a "
      "recorded sequence (no board)");
  app.add_option("--input", args->input, "Sequence folder with left/ and right/ board images (with --refine: of tools)")
      ->required();
  app.add_option("--board", args->board,
                 "checkerboard:COLSxROWS:SQUARE_MM (inner corners, square side in mm) or "
                 "charuco:SQUARESXxSQUARESY:SQUARE_MM:MARKER_MM[:DICT] (squares; DICT an OpenCV "
                 "dictionary, default DICT_4X4_50); required unless --refine");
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
  app.add_flag("--refine", args->refine,
               "Refine the right camera's pose against the left from the tools seen in --input, tracked with --rig "
               "(docs/calibration.md, \"Refinement\"); writes --out only when the refinement is accepted (exit 1 when refused)");
  app.add_option("--rig", args->rig, "--refine: the rig file to refine (kept as it is)");
  app.add_option("--tools", args->tools, "--refine: tool definition files or folders of *.json (default: SEQ/tools/)");
  app.add_option("--min-frames", args->refinement.min_frames, "--refine: fewest frames with tools in both views")
      ->capture_default_str()->check(CLI::Range(2, 1000000));
  app.add_option("--min-markers", args->refinement.min_markers, "--refine: fewest markers seen in both views")
      ->capture_default_str()->check(CLI::Range(1, 100000000));
  app.add_option("--min-spread", args->refinement.min_spread_mm,
                 "--refine: smallest spread of the tool positions across their second principal axis, mm")
      ->capture_default_str()->check(CLI::Range(0.0, 1e5));
  app.add_flag("--refine-focal", args->refinement.refine_focal,
               "--refine: also the right camera's focal length, where the window determines it (tools spread across and "
               "in depth; docs/calibration.md, \"Refinement\")");
  app.add_option("--max-point-sigma", args->refinement.max_point_sigma_mm,
                 "--refine: most uncertainty the update may leave on a triangulated point (1 sigma), mm")
      ->capture_default_str()->check(CLI::Range(0.0, 1e3));
  return [args] { return RunCalibrateCommand(*args); };
});
