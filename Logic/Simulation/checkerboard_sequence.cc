// Calibration board sequences: board poses spread through the working volume as Zhang's method
// needs (non-parallel planes, Zhang 2000 sec. 3.3; image coverage for the distortion terms), rendered
// with checkerboard_renderer and the sensor model. Partly visible views are what ChArUco boards allow
// (OpenCV's ChArUco documentation: corners are identified, so occluded ones are simply missing).
// See checkerboard_sequence.h.
#include "Simulation/checkerboard_sequence.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>

#include "Sequence/sequence_folder.h"

namespace nir {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

}  // namespace

std::vector<Eigen::Isometry3d> SampleBoardPoses(const StereoRig& rig,
                                                const BoardSequenceOptions& options) {
  if (options.views < 1) throw std::invalid_argument("board sequence: views must be positive");
  if (!(options.min_depth_mm > 0.0) || options.max_depth_mm < options.min_depth_mm) {
    throw std::invalid_argument("board sequence: depth range must be positive and ordered");
  }
  std::mt19937_64 random(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  if (options.partial_views < 0 || options.single_camera_views < 0) {
    throw std::invalid_argument("board sequence: view counts must not be negative");
  }
  if (options.partial_views > 0 &&
      !(options.partial_min_fraction > 0.0 &&
        options.partial_min_fraction <= options.partial_max_fraction &&
        options.partial_max_fraction < 1.0)) {
    throw std::invalid_argument("board sequence: partial views need 0 < min fraction <= max < 1");
  }
  const PlanarBoard& board = options.board;
  const Eigen::Vector3d board_centre = BoardCentre(board);
  const std::vector<Eigen::Vector3d> corners = BoardCorners(board);
  // Fraction of the board's corners inside the image, margin_px in (0 if the board faces away).
  const auto fraction_inside = [&](const CameraModel& camera, const Eigen::Isometry3d& camera_from_board) {
    if (!BoardFacesCamera(camera_from_board)) return 0.0;
    int inside = 0;
    for (const auto& c : corners) inside += camera.Project(camera_from_board * c, options.margin_px) ? 1 : 0;
    return static_cast<double>(inside) / corners.size();
  };
  std::vector<Eigen::Isometry3d> poses;
  constexpr int kAttemptsPerView = 20000;
  const int singles_end = options.views + 2 * options.single_camera_views;
  const int total = singles_end + options.partial_views;
  for (int view = 0; view < total; ++view) {
    // Which camera the board is placed for: 0 both (seen from the left), 1 left only, 2 right only,
    // 3 both, partly outside the images.
    const int kind = view < options.views ? 0
                     : view < options.views + options.single_camera_views ? 1
                     : view < singles_end                                  ? 2
                                                                           : 3;
    const int stratum = kind == 0   ? view
                        : kind == 3 ? view - singles_end
                                    : (view - options.views) % std::max(1, options.single_camera_views);
    const int strata = kind == 0   ? options.views
                       : kind == 3 ? options.partial_views
                                   : std::max(1, options.single_camera_views);
    const CameraModel& camera = kind == 2 ? rig.right : rig.left;
    const Eigen::Isometry3d left_from_camera =
        kind == 2 ? rig.left_from_right() : Eigen::Isometry3d::Identity();
    bool accepted = false;
    for (int attempt = 0; attempt < kAttemptsPerView && !accepted; ++attempt) {
      // Depth stratified so that the views spread evenly over the range.
      const double depth = options.min_depth_mm + (options.max_depth_mm - options.min_depth_mm) *
                                                      (stratum + unit(random)) / strata;
      // A partial view's centre may lie beyond the image border, so that the board hangs over it.
      const double reach = kind == 3 ? 0.25 : 0.0;
      // Two draws in separate statements: the order of evaluation of function arguments is unspecified
      // (GCC goes right to left, Clang left to right), and a seed must give the same boards with
      // every compiler. The row is drawn first, as GCC builds always did, so seeds keep their boards.
      const double row_draw = unit(random);
      const double column_draw = unit(random);
      const Eigen::Vector2d pixel(((1.0 + 2.0 * reach) * column_draw - reach) * camera.width(),
                                  ((1.0 + 2.0 * reach) * row_draw - reach) * camera.height());
      const auto ray = camera.PixelToRay(pixel);
      if (!ray || ray->z() <= 0.0) continue;
      const Eigen::Vector3d centre = *ray * (depth / ray->z());
      const double tilt =
          (options.min_tilt_deg + (options.max_tilt_deg - options.min_tilt_deg) * unit(random)) *
          kDegToRad;
      const double axis_angle = 2.0 * M_PI * unit(random);
      const Eigen::Vector3d tilt_axis(std::cos(axis_angle), std::sin(axis_angle), 0.0);
      const double roll = (2.0 * unit(random) - 1.0) * options.max_roll_deg * kDegToRad;
      Eigen::Isometry3d camera_from_board = Eigen::Isometry3d::Identity();
      camera_from_board.linear() = (Eigen::AngleAxisd(tilt, tilt_axis) *
                                    Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
                                       .toRotationMatrix();
      camera_from_board.translation() = centre - camera_from_board.linear() * board_centre;
      const Eigen::Isometry3d left_from_board = left_from_camera * camera_from_board;
      if (kind == 3) {
        const double left = fraction_inside(rig.left, left_from_board);
        const double right = fraction_inside(rig.right, rig.right_from_left * left_from_board);
        const double both = std::min(left, right);
        if (both < options.partial_min_fraction || both > options.partial_max_fraction) continue;
        poses.push_back(left_from_board);
        accepted = true;
        continue;
      }
      const bool in_left = BoardFullyVisible(rig.left, board, left_from_board, options.margin_px);
      if (kind != 2 && !in_left) continue;
      const bool in_right = BoardFullyVisible(rig.right, board, rig.right_from_left * left_from_board,
                                              options.margin_px);
      if (kind != 1 && !in_right) continue;
      // A single-camera view is one the stereo set cannot supply.
      if (kind != 0 && in_left && in_right) continue;
      poses.push_back(left_from_board);
      accepted = true;
    }
    if (!accepted) {
      throw std::runtime_error("board sequence: no pose of the board at view " +
                               std::to_string(view) + " is fully visible in " +
                               (kind == 0   ? "both cameras"
                                : kind == 1 ? "the left camera"
                                : kind == 2 ? "the right camera"
                                            : "both cameras in part") +
                               "; use a smaller board or a larger depth");
    }
  }
  return poses;
}

BoardSequenceRenderer::BoardSequenceRenderer(const StereoRig& rig,
                                             const BoardSequenceOptions& options)
    : rig_(rig),
      options_(options),
      left_(rig.left),
      right_(rig.right),
      left_sensor_(options.sensor, rig.left.width(), rig.left.height()),
      right_sensor_(options.sensor, rig.right.width(), rig.right.height()) {}

StereoFrame BoardSequenceRenderer::Render(const Eigen::Isometry3d& left_from_board,
                                          int index) const {
  StereoFrame frame;
  frame.index = index;
  char name[16];
  std::snprintf(name, sizeof(name), "%06d", index);
  frame.name = name;
  frame.timestamp_left = frame.timestamp_right = index;  // one board placement per second
  const cv::Mat left_signal = left_.RenderSignal(options_.board, left_from_board, options_.exposure);
  const cv::Mat right_signal = right_.RenderSignal(
      options_.board, rig_.right_from_left * left_from_board, options_.exposure);
  frame.left = left_sensor_.ExposeFull(left_signal, MixSeed(options_.seed, 2 * index));
  frame.right = right_sensor_.ExposeFull(right_signal, MixSeed(options_.seed, 2 * index + 1));
  return frame;
}

std::vector<Eigen::Isometry3d> WriteBoardSequence(const StereoRig& rig,
                                                  const BoardSequenceOptions& options,
                                                  const std::string& folder) {
  const std::vector<Eigen::Isometry3d> poses = SampleBoardPoses(rig, options);
  SequenceWriter writer(folder);
  writer.WriteRig(rig);
  {
    nlohmann::json description;
    if (const auto* board = std::get_if<Checkerboard>(&options.board)) {
      description = {{"type", "checkerboard"},
                     {"inner_cols", board->inner_cols},
                     {"inner_rows", board->inner_rows},
                     {"square_mm", board->square_mm},
                     {"border_mm", board->border_mm}};
    } else {
      const auto& textured = std::get<TexturedBoard>(options.board);
      const auto outer = textured.OuterCorners();
      description = {{"type", textured.type()},
                     {"spec", textured.spec()},
                     {"corners", textured.Corners().size()},
                     {"outer_mm", {outer[0].x(), outer[0].y(), outer[2].x(), outer[2].y()}},
                     {"texel_mm", textured.texel_mm()}};
    }
    std::ofstream board_file(folder + "/board.json");
    board_file << description.dump(2) << "\n";
    if (!board_file) throw SequenceError(folder + "/board.json: cannot be written");
  }
  BoardSequenceRenderer renderer(rig, options);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const StereoFrame frame = renderer.Render(poses[i], static_cast<int>(i));
    writer.Write(frame);
    TrackedFrame truth;
    truth.frame = frame.name;
    truth.timestamp = frame.timestamp();
    ToolPose pose;
    pose.name = "Board";
    pose.visible = true;
    pose.tracker_from_tool = poses[i];
    truth.tools.push_back(pose);
    writer.AppendTruth(truth);
  }
  return poses;
}

}  // namespace nir
