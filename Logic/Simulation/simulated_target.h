// The board the simulator renders for a calibration target (the one place where a `--board` spec
// becomes a rendered board, shared by `nirtrack simulate-board` and the evaluation's calibrated rig):
// a checkerboard is shaded analytically (Simulation/checkerboard_renderer.h); a ChArUco board is the
// image OpenCV's aruco module prints for it (cv::aruco::CharucoBoard::draw, OpenCV 4.6 contrib),
// drawn at a fine texel pitch and sampled with the same area coverage. Both have a white border of
// one square and the calibration corners the target's ObjectPoints() list, in the same order.
#pragma once

#include <opencv2/core.hpp>

#include "Calibration/calibration_target.h"
#include "Simulation/checkerboard_renderer.h"

namespace nir {

// texel_mm: the pitch of a ChArUco board's image (rounded so that a square is a whole number of
// texels); 0.25 mm is a third of a pixel of the paper's 8 mm lenses at 1.2 m.
PlanarBoard SimulatedBoardFor(const CalibrationTarget& target, double texel_mm = 0.25);

// The printed image of a ChArUco target, texels_per_square texels per square side, no border.
cv::Mat DrawCharucoTarget(const CalibrationTarget& target, int texels_per_square);

}  // namespace nir
