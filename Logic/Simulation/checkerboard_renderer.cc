// Board rendering by ray casting through pixel corners with adaptive supersampling: Pharr,
// Jakob & Humphreys, "Physically Based Rendering" (3rd ed.), ch. 7; Lambertian shading under
// co-located illumination (irradiance ~ cos(theta) / d^2). Uniform footprints on a textured board are
// told by a summed-area table (Crow, SIGGRAPH 1984). See checkerboard_renderer.h.
#include "Simulation/checkerboard_renderer.h"

#include "Simulation/lens_ray_cache.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <utility>

namespace nir {
namespace {

// Shading of a checkerboard for the renderer: the shade at a point, and whether a pixel footprint
// (its four corner hits) lies in one square (or all in the border, or all off the board).
struct CheckerboardShading {
  const Checkerboard& board;

  int ShadeAt(double x, double y) const { return board.ShadeAt(x, y); }

  std::optional<int> Uniform(const Eigen::Vector2d& p00, const Eigen::Vector2d& p10,
                             const Eigen::Vector2d& p01, const Eigen::Vector2d& p11) const {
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
    if (cell(p10) == c && cell(p01) == c && cell(p11) == c) return ShadeAt(p00.x(), p00.y());
    return std::nullopt;
  }
};

// Shading of a textured board: a footprint is uniform when every texel of its bounding box (which
// holds the bilinear samples) has one shade.
struct TexturedShading {
  const TexturedBoard& board;

  int ShadeAt(double x, double y) const { return board.ShadeAt(x, y); }

  std::optional<int> Uniform(const Eigen::Vector2d& p00, const Eigen::Vector2d& p10,
                             const Eigen::Vector2d& p01, const Eigen::Vector2d& p11) const {
    return board.UniformShade(p00.cwiseMin(p10).cwiseMin(p01).cwiseMin(p11),
                              p00.cwiseMax(p10).cwiseMax(p01).cwiseMax(p11));
  }
};

// The renderer's pixel loop for any shading (see RenderSignal).
template <class Shading>
cv::Mat RenderPlanar(const CameraModel& camera, const std::vector<Eigen::Vector3f>& corner_rays,
                     const Shading& shading, const Eigen::Isometry3d& camera_from_board,
                     const CheckerboardExposure& exposure) {
  const int width = camera.width(), height = camera.height();
  const int w = width + 1;
  const Eigen::Matrix3d board_from_camera_rotation = camera_from_board.linear().transpose();
  const Eigen::Vector3d origin = camera_from_board.translation();      // board origin, camera frame
  const Eigen::Vector3d normal = camera_from_board.linear().col(2);    // board z, camera frame
  const double plane_offset = normal.dot(origin);

  // Board coordinates (x, y) where each pixel corner's ray meets the plane; NaN on a miss. The pixel
  // loops below are written on scalars: they run for every pixel of every rendered view, and Eigen's
  // small-vector temporaries are not inlined in the sanitizer builds (ten times slower there).
  const double r00 = board_from_camera_rotation(0, 0), r01 = board_from_camera_rotation(0, 1),
               r02 = board_from_camera_rotation(0, 2), r10 = board_from_camera_rotation(1, 0),
               r11 = board_from_camera_rotation(1, 1), r12 = board_from_camera_rotation(1, 2);
  std::vector<Eigen::Vector2d> hits(corner_rays.size());
  std::vector<double> hit_distance(corner_rays.size(), 0.0);
  cv::parallel_for_(cv::Range(0, height + 1), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      for (int u = 0; u < w; ++u) {
        const std::size_t k = static_cast<std::size_t>(v) * w + u;
        const double rx = corner_rays[k].x(), ry = corner_rays[k].y(), rz = corner_rays[k].z();
        const double denominator = normal.x() * rx + normal.y() * ry + normal.z() * rz;
        const double lambda = denominator != 0.0 ? plane_offset / denominator : -1.0;
        if ((rx == 0.0 && ry == 0.0 && rz == 0.0) || !(lambda > 0.0)) {
          hits[k] = Eigen::Vector2d::Constant(std::nan(""));
          continue;
        }
        const double dx = lambda * rx - origin.x(), dy = lambda * ry - origin.y(), dz = lambda * rz - origin.z();
        hits[k] = Eigen::Vector2d(r00 * dx + r01 * dy + r02 * dz, r10 * dx + r11 * dy + r12 * dz);
        hit_distance[k] = lambda;
      }
    }
  });

  const double black = exposure.black_reflectance;
  const int n = std::max(1, exposure.supersampling);
  const auto finite = [](const Eigen::Vector2d& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); };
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
        if (!finite(p00) || !finite(p10) || !finite(p01) || !finite(p11)) continue;
        double reflectance;
        const auto value = [&](int shade) { return shade < 0 ? 0.0 : (shade == 0 ? black : 1.0); };
        if (const std::optional<int> uniform = shading.Uniform(p00, p10, p01, p11)) {
          reflectance = value(*uniform);
        } else {
          // Bilinear samples of the footprint at the centres of an n x n grid.
          double sum = 0.0;
          for (int b = 0; b < n; ++b) {
            const double t = (b + 0.5) / n;
            for (int a = 0; a < n; ++a) {
              const double s = (a + 0.5) / n;
              const double x = (1 - t) * ((1 - s) * p00.x() + s * p10.x()) + t * ((1 - s) * p01.x() + s * p11.x());
              const double y = (1 - t) * ((1 - s) * p00.y() + s * p10.y()) + t * ((1 - s) * p01.y() + s * p11.y());
              sum += value(shading.ShadeAt(x, y));
            }
          }
          reflectance = sum / (n * n);
        }
        if (reflectance <= 0.0) continue;
        // Lambertian under co-located light: cos(incidence) / distance^2, at the pixel centre.
        const Eigen::Vector3f& c00 = corner_rays[k00];
        const Eigen::Vector3f& c10 = corner_rays[k10];
        const Eigen::Vector3f& c01 = corner_rays[k01];
        const Eigen::Vector3f& c11 = corner_rays[k11];
        const double cx = static_cast<double>(c00.x() + c10.x() + c01.x() + c11.x());
        const double cy = static_cast<double>(c00.y() + c10.y() + c01.y() + c11.y());
        const double cz = static_cast<double>(c00.z() + c10.z() + c01.z() + c11.z());
        const double centre_norm = std::sqrt(cx * cx + cy * cy + cz * cz);
        const double distance =
            0.25 * (hit_distance[k00] + hit_distance[k10] + hit_distance[k01] + hit_distance[k11]);
        const double cosine =
            centre_norm > 0.0 ? std::abs(normal.x() * cx + normal.y() * cy + normal.z() * cz) / centre_norm : 0.0;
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

bool OutlineVisible(const CameraModel& camera, const std::vector<Eigen::Vector3d>& outer,
                    const Eigen::Isometry3d& camera_from_board, double margin_px) {
  if (!BoardFacesCamera(camera_from_board)) return false;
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

}  // namespace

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

TexturedBoard::TexturedBoard(const cv::Mat& image, double texel_mm, const Eigen::Vector2d& origin_mm,
                             std::vector<Eigen::Vector3d> corners, std::string type, std::string spec)
    : texel_mm_(texel_mm),
      origin_mm_(origin_mm),
      corners_(std::move(corners)),
      type_(std::move(type)),
      spec_(std::move(spec)) {
  if (image.type() != CV_8UC1 || image.empty()) {
    throw std::invalid_argument("textured board: the image must be 8-bit mono and not empty");
  }
  if (!(texel_mm > 0.0)) throw std::invalid_argument("textured board: texel size must be positive");
  cv::threshold(image, white_, 127, 1, cv::THRESH_BINARY);
  cv::integral(white_, integral_, CV_32S);
}

std::vector<Eigen::Vector3d> TexturedBoard::OuterCorners() const {
  const double x0 = origin_mm_.x(), y0 = origin_mm_.y();
  const double x1 = x0 + white_.cols * texel_mm_, y1 = y0 + white_.rows * texel_mm_;
  return {{x0, y0, 0.0}, {x1, y0, 0.0}, {x1, y1, 0.0}, {x0, y1, 0.0}};
}

int TexturedBoard::ShadeAt(double x, double y) const {
  const double c = std::floor((x - origin_mm_.x()) / texel_mm_);
  const double r = std::floor((y - origin_mm_.y()) / texel_mm_);
  if (!(c >= 0.0 && r >= 0.0 && c < white_.cols && r < white_.rows)) return -1;
  return white_.at<std::uint8_t>(static_cast<int>(r), static_cast<int>(c));
}

std::optional<int> TexturedBoard::UniformShade(const Eigen::Vector2d& low,
                                               const Eigen::Vector2d& high) const {
  const double c0 = std::floor((low.x() - origin_mm_.x()) / texel_mm_);
  const double r0 = std::floor((low.y() - origin_mm_.y()) / texel_mm_);
  const double c1 = std::floor((high.x() - origin_mm_.x()) / texel_mm_);
  const double r1 = std::floor((high.y() - origin_mm_.y()) / texel_mm_);
  if (c1 < 0.0 || r1 < 0.0 || c0 >= white_.cols || r0 >= white_.rows) return -1;  // all off
  if (c0 < 0.0 || r0 < 0.0 || c1 >= white_.cols || r1 >= white_.rows) return std::nullopt;
  const int a = static_cast<int>(c0), b = static_cast<int>(r0);
  const int c = static_cast<int>(c1) + 1, d = static_cast<int>(r1) + 1;
  const long long white = static_cast<long long>(integral_.at<int>(d, c)) - integral_.at<int>(b, c) -
                          integral_.at<int>(d, a) + integral_.at<int>(b, a);
  if (white == 0) return 0;
  if (white == static_cast<long long>(c - a) * (d - b)) return 1;
  return std::nullopt;
}

std::vector<Eigen::Vector3d> BoardCorners(const PlanarBoard& board) {
  if (const auto* checkerboard = std::get_if<Checkerboard>(&board)) return checkerboard->InnerCorners();
  return std::get<TexturedBoard>(board).Corners();
}

std::vector<Eigen::Vector3d> BoardOuterCorners(const PlanarBoard& board) {
  return std::visit([](const auto& b) { return b.OuterCorners(); }, board);
}

Eigen::Vector3d BoardCentre(const PlanarBoard& board) {
  if (const auto* checkerboard = std::get_if<Checkerboard>(&board)) {
    return Eigen::Vector3d((checkerboard->inner_cols - 1) * checkerboard->square_mm / 2.0,
                           (checkerboard->inner_rows - 1) * checkerboard->square_mm / 2.0, 0.0);
  }
  const auto& corners = std::get<TexturedBoard>(board).Corners();
  if (corners.empty()) throw std::invalid_argument("textured board: no corners");
  Eigen::Vector3d low = corners.front(), high = corners.front();
  for (const auto& c : corners) {
    low = low.cwiseMin(c);
    high = high.cwiseMax(c);
  }
  return 0.5 * (low + high);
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
  return RenderPlanar(camera_, corner_rays_, CheckerboardShading{board}, camera_from_board, exposure);
}

cv::Mat CheckerboardRenderer::RenderSignal(const TexturedBoard& board,
                                           const Eigen::Isometry3d& camera_from_board,
                                           const CheckerboardExposure& exposure) const {
  return RenderPlanar(camera_, corner_rays_, TexturedShading{board}, camera_from_board, exposure);
}

cv::Mat CheckerboardRenderer::RenderSignal(const PlanarBoard& board,
                                           const Eigen::Isometry3d& camera_from_board,
                                           const CheckerboardExposure& exposure) const {
  return std::visit([&](const auto& b) { return RenderSignal(b, camera_from_board, exposure); },
                    board);
}

std::vector<std::optional<Eigen::Vector2d>> ProjectBoardCorners(
    const CameraModel& camera, const Checkerboard& board, const Eigen::Isometry3d& camera_from_board) {
  std::vector<std::optional<Eigen::Vector2d>> pixels;
  for (const auto& corner : board.InnerCorners()) {
    pixels.push_back(camera.Project(camera_from_board * corner));
  }
  return pixels;
}

bool BoardFacesCamera(const Eigen::Isometry3d& camera_from_board) {
  // The printed face looks along the board's -z: the camera centre must be on that side.
  return camera_from_board.inverse().translation().z() < 0.0;
}

bool BoardFullyVisible(const CameraModel& camera, const Checkerboard& board,
                       const Eigen::Isometry3d& camera_from_board, double margin_px) {
  return OutlineVisible(camera, board.OuterCorners(), camera_from_board, margin_px);
}

bool BoardFullyVisible(const CameraModel& camera, const PlanarBoard& board,
                       const Eigen::Isometry3d& camera_from_board, double margin_px) {
  return OutlineVisible(camera, BoardOuterCorners(board), camera_from_board, margin_px);
}

std::vector<std::optional<Eigen::Vector2d>> ProjectBoardCorners(
    const CameraModel& camera, const PlanarBoard& board, const Eigen::Isometry3d& camera_from_board) {
  std::vector<std::optional<Eigen::Vector2d>> pixels;
  for (const auto& corner : BoardCorners(board)) {
    pixels.push_back(camera.Project(camera_from_board * corner));
  }
  return pixels;
}

}  // namespace nir
