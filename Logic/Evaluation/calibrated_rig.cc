// Rendered calibration boards -> Zhang stereo calibration (see calibrated_rig.h).
#include "Evaluation/calibrated_rig.h"

#include <chrono>
#include <cmath>

#include "Calibration/calibration_target.h"
#include "Simulation/simulated_target.h"
#include "Simulation/checkerboard_sequence.h"

namespace nir {

CalibratedRig CalibrateRenderedRig(const StereoRig& truth, const RigCalibrationOptions& options,
                                   const std::function<void(const std::string&)>& progress) {
  const auto start = std::chrono::steady_clock::now();
  const CalibrationTarget target = ParseCalibrationTarget(options.board);
  BoardSequenceOptions boards;
  boards.board = SimulatedBoardFor(target);
  boards.views = options.views;
  boards.seed = options.seed;
  boards.sensor = options.sensor;
  const std::vector<Eigen::Isometry3d> poses = SampleBoardPoses(truth, boards);
  const BoardSequenceRenderer renderer(truth, boards);
  std::vector<StereoBoardView> views;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const StereoFrame frame = renderer.Render(poses[i], static_cast<int>(i));
    StereoBoardView view = DetectStereoBoardView(frame, target);
    view.name = "board" + std::to_string(i);
    if (progress)
      progress("calibration view " + std::to_string(i + 1) + "/" + std::to_string(poses.size()));
    views.push_back(std::move(view));
  }
  CalibratedRig result;
  result.calibration =
      CalibrateStereo(views, target, cv::Size(truth.left.width(), truth.left.height()));
  const StereoRig& rig = result.calibration.rig;
  result.focal_error_left_px =
      std::max(std::abs(rig.left.fx() - truth.left.fx()), std::abs(rig.left.fy() - truth.left.fy()));
  result.focal_error_right_px = std::max(std::abs(rig.right.fx() - truth.right.fx()),
                                         std::abs(rig.right.fy() - truth.right.fy()));
  result.baseline_error_mm = rig.baseline_mm() - truth.baseline_mm();
  const Eigen::AngleAxisd delta(rig.right_from_left.linear() *
                                truth.right_from_left.linear().transpose());
  result.rotation_error_deg = delta.angle() * 180.0 / M_PI;
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace nir
