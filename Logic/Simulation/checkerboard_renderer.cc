// Checkerboard rendering by ray casting through pixel corners with adaptive supersampling: Pharr,
// Jakob & Humphreys, "Physically Based Rendering" (3rd ed.), ch. 7; Lambertian shading under
// co-located illumination (irradiance ~ cos(theta) / d^2). See checkerboard_renderer.h.
#include "Simulation/checkerboard_renderer.h"

#include "Simulation/lens_ray_cache.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace nir {

std::vector<Eigen::Vector3d> Checkerboard::InnerCorners() const {
  std::vector<Eigen::Vector3d> corners;
  for (int j = 0; j < inner_rows; ++j) {
    for (int i = 0; i < inner_cols; ++i) corners.emplace_back(i * square_mm, j * square_mm, 0.0);
  }
  return corners;
}

std::vector<Eigen::Vector3d> Checkerboard::OuterCorners() const {
  const double x0 = -square_mm - border_mm, y0 = -square_mm - border_mm;
  const double x1 = inner_cols * square_mm + border_mm, y1 = inner_rows * square_mm + border_mm;
  return {{x0, y0, 0.0}, {x1, y0, 0.0}, {x1, y1, 0.0}, {x0, y1, 0.0}};
}

int Checkerboard::ShadeAt(double x, double y) const {
  const double x0 = -square_mm, y0 = -square_mm;
  const double x1 = inner_cols * square_mm, y1 = inner_rows * square_mm;
  if (x < x0 - border_mm || x > x1 + border_mm || y < y0 - border_mm || y > y1 + border_mm) return -1;
  if (x < x0 || x >= x1 || y < y0 || y >= y1) return 1;  // border
  const int a = static_cast<int>(std::floor(x / square_mm));
  const int b = static_cast<int>(std::floor(y / square_mm));
  return ((a + b) & 1) ? 1 : 0;  // square (0, 0) black
}

CheckerboardRenderer::CheckerboardRenderer(const CameraModel& camera) : camera_(camera) {
  // The simulator's lens ray cache (shared with the sphere renderer): normalized coordinates of
  // every pixel corner through the distorted lens, NaN-free only inside the one-to-one region.
  LensRayCache lens(camera);
  const int w = camera.width() + 1, h = camera.height() + 1;
  corner_rays_.assign(static_cast<std::size_t>(w) * h, Eigen::Vector3f::Zero());
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      float x = 0.f, y = 0.f;
      if (lens.Corner(u, v, &x, &y)) {
        corner_rays_[static_cast<std::size_t>(v) * w + u] = Eigen::Vector3f(x, y, 1.f).normalized();
      }
    }
  }
}

cv::Mat CheckerboardRenderer::RenderSignal(const Checkerboard& board,
                                           const Eigen::Isometry3d& camera_from_board,
                                           const CheckerboardExposure& exposure) const {
  const int width = camera_.width(), height = camera_.height();
  const int w = width + 1;
  const Eigen::Matrix3d board_from_camera_rotation = camera_from_board.linear().transpose();
  const Eigen::Vector3d origin = camera_from_board.translation();      // board origin, camera frame
  const Eigen::Vector3d normal = camera_from_board.linear().col(2);    // board z, camera frame
  const double plane_offset = normal.dot(origin);

  // Board coordinates (x, y) where each pixel corner's ray meets the plane; NaN on a miss.
  std::vector<Eigen::Vector2d> hits(corner_rays_.size());
  std::vector<double> hit_distance(corner_rays_.size(), 0.0);
  cv::parallel_for_(cv::Range(0, height + 1), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      for (int u = 0; u < w; ++u) {
        const std::size_t k = static_cast<std::size_t>(v) * w + u;
        const Eigen::Vector3d ray = corner_rays_[k].cast<double>();
        const double denominator = normal.dot(ray);
        const double lambda = denominator != 0.0 ? plane_offset / denominator : -1.0;
        if (ray.isZero() || !(lambda > 0.0)) {
          hits[k] = Eigen::Vector2d::Constant(std::nan(""));
          continue;
        }
        hits[k] = (board_from_camera_rotation * (lambda * ray - origin)).head<2>();
        hit_distance[k] = lambda;
      }
    }
  });

  const double black = exposure.black_reflectance;
  const int n = std::max(1, exposure.supersampling);
  cv::Mat signal(height, width, CV_32FC1, cv::Scalar(0));
  cv::parallel_for_(cv::Range(0, height), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      float* out = signal.ptr<float>(v);
      for (int u = 0; u < width; ++u) {
        const std::size_t k00 = static_cast<std::size_t>(v) * w + u, k10 = k00 + 1;
        const std::size_t k01 = k00 + w, k11 = k01 + 1;
        const Eigen::Vector2d& p00 = hits[k00];
        const Eigen::Vector2d& p10 = hits[k10];
        const Eigen::Vector2d& p01 = hits[k01];
        const Eigen::Vector2d& p11 = hits[k11];
        if (!p00.allFinite() || !p10.allFinite() || !p01.allFinite() || !p11.allFinite()) continue;
        const int s00 = board.ShadeAt(p00.x(), p00.y());
        double reflectance;
        const auto value = [&](int shade) { return shade < 0 ? 0.0 : (shade == 0 ? black : 1.0); };
        const bool same_cell = [&] {
          // All four corners in one square (or all in the border, or all off the board).
          const auto cell = [&](const Eigen::Vector2d& p) {
            const int shade = board.ShadeAt(p.x(), p.y());
            if (shade < 0) return std::pair<int, int>(-1000000, -1000000);
            const double x1 = board.inner_cols * board.square_mm;
            const double y1 = board.inner_rows * board.square_mm;
            if (p.x() < -board.square_mm || p.x() >= x1 || p.y() < -board.square_mm || p.y() >= y1)
              return std::pair<int, int>(1000000, 1000000);
            return std::pair<int, int>(static_cast<int>(std::floor(p.x() / board.square_mm)),
                                       static_cast<int>(std::floor(p.y() / board.square_mm)));
          };
          const auto c = cell(p00);
          return cell(p10) == c && cell(p01) == c && cell(p11) == c;
        }();
        if (same_cell) {
          reflectance = value(s00);
        } else {
          double sum = 0.0;
          for (int b = 0; b < n; ++b) {
            const double t = (b + 0.5) / n;
            for (int a = 0; a < n; ++a) {
              const double s = (a + 0.5) / n;
              const Eigen::Vector2d p = (1 - t) * ((1 - s) * p00 + s * p10) +
                                        t * ((1 - s) * p01 + s * p11);
              sum += value(board.ShadeAt(p.x(), p.y()));
            }
          }
          reflectance = sum / (n * n);
        }
        if (reflectance <= 0.0) continue;
        // Lambertian under co-located light: cos(incidence) / distance^2, at the pixel centre.
        const Eigen::Vector3d centre_ray =
            (corner_rays_[k00] + corner_rays_[k10] + corner_rays_[k01] + corner_rays_[k11])
                .cast<double>()
                .normalized();
        const double distance =
            0.25 * (hit_distance[k00] + hit_distance[k10] + hit_distance[k01] + hit_distance[k11]);
        const double cosine = std::abs(normal.dot(centre_ray));
        const double falloff = std::pow(exposure.reference_distance_mm / distance, 2);
        out[u] = static_cast<float>(exposure.white_electrons * reflectance * cosine * falloff);
      }
    }
  });
  if (exposure.blur_sigma_px > 0.0) {
    cv::GaussianBlur(signal, signal, cv::Size(0, 0), exposure.blur_sigma_px);
  }
  return signal;
}

std::vector<std::optional<Eigen::Vector2d>> ProjectBoardCorners(
    const CameraModel& camera, const Checkerboard& board, const Eigen::Isometry3d& camera_from_board) {
  std::vector<std::optional<Eigen::Vector2d>> pixels;
  for (const auto& corner : board.InnerCorners()) {
    pixels.push_back(camera.Project(camera_from_board * corner));
  }
  return pixels;
}

bool BoardFullyVisible(const CameraModel& camera, const Checkerboard& board,
                       const Eigen::Isometry3d& camera_from_board, double margin_px) {
  // The printed face looks along the board's -z: the camera centre must be on that side.
  const Eigen::Vector3d camera_in_board = camera_from_board.inverse().translation();
  if (camera_in_board.z() >= 0.0) return false;
  const auto outer = board.OuterCorners();
  constexpr int kSamplesPerEdge = 16;
  for (int e = 0; e < 4; ++e) {
    const Eigen::Vector3d& a = outer[e];
    const Eigen::Vector3d& b = outer[(e + 1) % 4];
    for (int s = 0; s < kSamplesPerEdge; ++s) {
      const Eigen::Vector3d p = a + (b - a) * (static_cast<double>(s) / kSamplesPerEdge);
      if (!camera.Project(camera_from_board * p, margin_px)) return false;
    }
  }
  return true;
}

}  // namespace nir
