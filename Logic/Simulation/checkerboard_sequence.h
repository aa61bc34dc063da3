// Rendered calibration board sequences (checkerboard or a textured board such as ChArUco): N stereo
// views of a planar board with poses spread through the working volume of a rig (depths stratified
// over [min, max], board centres anywhere in the left image, tilts about random in-plane axes), each
// accepted only if the whole board is seen by both cameras; optionally views seen by one camera only,
// and views with part of the board outside the images. Written as a sequence folder
// (docs/interfaces.md) with rig.yml (the true rig), board.json (the board, extension of the format)
// and truth.jsonl (tool "Board": left_from_board).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "Geometry/stereo_rig.h"
#include "Sequence/stereo_frame.h"
#include "Simulation/checkerboard_renderer.h"
#include "Simulation/sensor_model.h"

namespace nir {

struct BoardSequenceOptions {
  PlanarBoard board;  // a Checkerboard by default
  int views = 20;                // board fully visible in both cameras
  // Extra views per camera where the board need only be fully visible in that camera: they reach the
  // image regions outside the stereo overlap, which the intrinsics (distortion, principal point)
  // need. Written after the stereo views: left-only, then right-only.
  int single_camera_views = 0;
  // Extra stereo views with part of the board outside the images: between partial_min_fraction and
  // partial_max_fraction of the board's corners lie inside both images (margin_px in), the rest
  // outside at least one. Only a board whose corners are identified (ChArUco) can use them. Written
  // last.
  int partial_views = 0;
  double partial_min_fraction = 0.4;
  double partial_max_fraction = 0.8;
  std::uint64_t seed = 1;
  double min_depth_mm = 1200.0;  // board centre depth in the left camera
  double max_depth_mm = 1800.0;
  double min_tilt_deg = 10.0;    // board normal away from the left camera's axis
  double max_tilt_deg = 45.0;
  double max_roll_deg = 20.0;    // in-plane rotation (kept small: corner order stays unambiguous)
  double margin_px = 12.0;       // whole board at least this far inside both images
  CheckerboardExposure exposure;
  SensorParameters sensor;
};

// left_from_board poses (views stereo poses, then single_camera_views left-only and as many
// right-only, then partial_views partly outside the images); throws std::runtime_error if the rig cannot see the board fully at the
// requested depths (after many attempts per view).
std::vector<Eigen::Isometry3d> SampleBoardPoses(const StereoRig& rig,
                                                const BoardSequenceOptions& options);

// Renders views with the renderers' cameras (left, right of `rig`), noise seeded per view.
class BoardSequenceRenderer {
 public:
  BoardSequenceRenderer(const StereoRig& rig, const BoardSequenceOptions& options);
  StereoFrame Render(const Eigen::Isometry3d& left_from_board, int index) const;

 private:
  StereoRig rig_;
  BoardSequenceOptions options_;
  CheckerboardRenderer left_, right_;
  SensorModel left_sensor_, right_sensor_;
};

// Samples poses, renders and writes the sequence folder; returns the poses (left_from_board).
std::vector<Eigen::Isometry3d> WriteBoardSequence(const StereoRig& rig,
                                                  const BoardSequenceOptions& options,
                                                  const std::string& folder);

}  // namespace nir
