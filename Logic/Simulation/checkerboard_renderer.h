// Renders a planar calibration target through a camera model: every pixel's footprint is
// found by casting rays through its corners (the simulator's LensRayCache, i.e. CameraModel's
// undistortion, the exact inverse of the distortion the calibration estimates) onto the board plane; pixels whose four corners
// fall in one uniformly shaded region take its shade, the others are supersampled (bilinear in board coordinates
// between the corners) to integrate the edges' area coverage. The signal is Lambertian under
// illuminators beside the lens: irradiance falls as 1/d^2 and the radiance seen goes as the cosine of
// the incidence. Pharr, Jakob & Humphreys, "Physically Based Rendering" (3rd ed.), ch. 7 (sampling).
// Two kinds of board: the checkerboard, shaded analytically, and a board printed from a binary image
// (TexturedBoard, e.g. a ChArUco board drawn by OpenCV's aruco module), sampled texel by texel in board
// coordinates, with a summed-area table (Crow, "Summed-area tables for texture mapping", SIGGRAPH
// 1984) telling uniform footprints from edge ones.
// Noise and background come from the sensor model (Simulation/sensor_model.h).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "Geometry/camera_model.h"

namespace nir {

// A checkerboard of (inner_cols + 1) x (inner_rows + 1) squares with a white border. Board frame:
// origin at the first inner corner, x along a row of inner corners, y down the columns, z into the
// board (the printed face looks along -z), so inner corner (i, j) is at (i s, j s, 0): OpenCV's
// object points, in the order findChessboardCorners returns them (row by row).
struct Checkerboard {
  int inner_cols = 9;
  int inner_rows = 6;
  double square_mm = 40.0;
  double border_mm = 40.0;  // white margin around the squares

  std::vector<Eigen::Vector3d> InnerCorners() const;
  // The four outer corners of the board (border included), board frame.
  std::vector<Eigen::Vector3d> OuterCorners() const;
  // 0 black, 1 white, -1 off the board, at board-frame point (x, y). Square (0, 0), the one whose
  // inner corner is the origin, is black.
  int ShadeAt(double x, double y) const;
};

// A planar board printed from a binary image: texel (c, r) covers the board-frame square
// [x0 + c t, x0 + (c + 1) t) x [y0 + r t, y0 + (r + 1) t) (t = texel_mm, (x0, y0) = origin_mm), so x
// runs along the image's columns, y down its rows and z into the board (the printed face looks along
// -z), as for Checkerboard. Everything outside the image is off the board: the image includes the
// white border.
class TexturedBoard {
 public:
  TexturedBoard() = default;
  // image: CV_8UC1, above 127 white, else black. corners: the calibration corners (board frame),
  // indexed as the calibration indexes them. type, spec: what board.json records.
  TexturedBoard(const cv::Mat& image, double texel_mm, const Eigen::Vector2d& origin_mm,
                std::vector<Eigen::Vector3d> corners, std::string type, std::string spec);

  const std::vector<Eigen::Vector3d>& Corners() const { return corners_; }
  // The four corners of the printed area (border included), board frame.
  std::vector<Eigen::Vector3d> OuterCorners() const;
  // 0 black, 1 white, -1 off the board, at board-frame point (x, y).
  int ShadeAt(double x, double y) const;
  // The shade every texel meeting the box [low, high] (board frame) shares: 0 or 1; -1 if the whole
  // box is off the board; nullopt if it holds both shades or lies partly off the board.
  std::optional<int> UniformShade(const Eigen::Vector2d& low, const Eigen::Vector2d& high) const;

  double texel_mm() const { return texel_mm_; }
  const Eigen::Vector2d& origin_mm() const { return origin_mm_; }
  cv::Size size() const { return white_.size(); }  // texels
  const std::string& type() const { return type_; }
  const std::string& spec() const { return spec_; }

 private:
  cv::Mat white_;     // CV_8UC1, 1 white, 0 black
  cv::Mat integral_;  // CV_32SC1 summed-area table of white_, (rows + 1) x (cols + 1)
  double texel_mm_ = 1.0;
  Eigen::Vector2d origin_mm_ = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector3d> corners_;
  std::string type_, spec_;
};

// A calibration board the simulator renders.
using PlanarBoard = std::variant<Checkerboard, TexturedBoard>;

// The calibration corners (Checkerboard: InnerCorners), the outer corners (border included), and the
// centre of the corners, board frame.
std::vector<Eigen::Vector3d> BoardCorners(const PlanarBoard& board);
std::vector<Eigen::Vector3d> BoardOuterCorners(const PlanarBoard& board);
Eigen::Vector3d BoardCentre(const PlanarBoard& board);

struct CheckerboardExposure {
  // Electrons of a white square facing the camera at reference_distance_mm (before the PSF).
  double white_electrons = 6000.0;
  double reference_distance_mm = 1500.0;
  double black_reflectance = 0.06;  // relative to white (printed black under 850 nm)
  int supersampling = 8;            // samples per pixel side in edge pixels
  double blur_sigma_px = 0.5;       // Gaussian PSF of the lens, pixels (0: none)
};

class CheckerboardRenderer {
 public:
  // Precomputes the rays through every pixel corner (u - 0.5, v - 0.5) of the camera (LensRayCache).
  explicit CheckerboardRenderer(const CameraModel& camera);
  const CameraModel& camera() const { return camera_; }

  // Board signal in electrons (CV_32FC1, camera size), zero off the board; background is the sensor
  // model's. camera_from_board maps board-frame points into the camera frame (mm).
  cv::Mat RenderSignal(const Checkerboard& board, const Eigen::Isometry3d& camera_from_board,
                       const CheckerboardExposure& exposure = {}) const;
  cv::Mat RenderSignal(const TexturedBoard& board, const Eigen::Isometry3d& camera_from_board,
                       const CheckerboardExposure& exposure = {}) const;
  cv::Mat RenderSignal(const PlanarBoard& board, const Eigen::Isometry3d& camera_from_board,
                       const CheckerboardExposure& exposure = {}) const;

 private:
  CameraModel camera_;
  // (width + 1) x (height + 1) unit rays, row-major; zero where the pixel corner has no preimage.
  std::vector<Eigen::Vector3f> corner_rays_;
};

// True projections of the inner corners (pixel coordinates, OpenCV convention), nullopt where a corner
// is behind the camera, folded by the lens, or outside the image by more than margin_px.
std::vector<std::optional<Eigen::Vector2d>> ProjectBoardCorners(
    const CameraModel& camera, const Checkerboard& board, const Eigen::Isometry3d& camera_from_board);
std::vector<std::optional<Eigen::Vector2d>> ProjectBoardCorners(
    const CameraModel& camera, const PlanarBoard& board, const Eigen::Isometry3d& camera_from_board);

// True if the whole board, border included, is in front of the camera, faces it, and projects inside
// the image at least margin_px from the border.
bool BoardFullyVisible(const CameraModel& camera, const Checkerboard& board,
                       const Eigen::Isometry3d& camera_from_board, double margin_px);
bool BoardFullyVisible(const CameraModel& camera, const PlanarBoard& board,
                       const Eigen::Isometry3d& camera_from_board, double margin_px);

// True if the board faces the camera (the camera is on the printed side).
bool BoardFacesCamera(const Eigen::Isometry3d& camera_from_board);

}  // namespace nir
