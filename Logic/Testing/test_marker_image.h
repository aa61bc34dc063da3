// Test support for the detection tests and benchmark (header only, not part of the library's API):
// exact images of spheres through a CameraModel, independent of both detectors. Each pixel is
// supersampled; a subsample is lit when its back-projected ray (CameraModel::PixelToRay) passes
// within the sphere's radius of its centre, so perspective and lens distortion are exact. A Gaussian
// point-spread function and Gaussian noise are added. Truth: the projection of the sphere centre.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <random>
#include <vector>

#include "Geometry/camera_model.h"

namespace nir::testing {

struct TestImageStyle {
  double background = 12.0;     // grey levels, 8-bit scale
  double amplitude = 200.0;     // sphere brightness above background
  double noise_sigma = 2.0;     // Gaussian noise, grey levels
  double psf_sigma_px = 0.7;    // Gaussian blur of the optics
  int supersampling = 4;        // per axis
  bool sixteen_bit = false;     // CV_16UC1 with every level scaled by 257
};

// Lights the pixels of a sphere (camera-frame centre, mm) into a float canvas; returns false when
// no part of it is in the image. `occluder` (optional): points of the image with
// occluder.dot((u, v, 1)) > 0 stay dark (a straight edge hiding part of the sphere).
inline bool AddSphere(cv::Mat& canvas, const CameraModel& camera, const Eigen::Vector3d& centre_mm,
                      double radius_mm, double amplitude, int supersampling,
                      const Eigen::Vector3d* occluder = nullptr) {
  const auto pixel = camera.Project(centre_mm, -50.0);
  if (!pixel) return false;
  const double radius_px = camera.focal_px() * radius_mm / centre_mm.z() * 1.6 + 4.0;
  const int x0 = std::max(0, static_cast<int>(pixel->x() - radius_px));
  const int x1 = std::min(canvas.cols - 1, static_cast<int>(pixel->x() + radius_px) + 1);
  const int y0 = std::max(0, static_cast<int>(pixel->y() - radius_px));
  const int y1 = std::min(canvas.rows - 1, static_cast<int>(pixel->y() + radius_px) + 1);
  const double sub = 1.0 / supersampling;
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      int lit = 0;
      for (int sy = 0; sy < supersampling; ++sy) {
        for (int sx = 0; sx < supersampling; ++sx) {
          const Eigen::Vector2d p(x - 0.5 + (sx + 0.5) * sub, y - 0.5 + (sy + 0.5) * sub);
          if (occluder && occluder->dot(Eigen::Vector3d(p.x(), p.y(), 1.0)) > 0.0) continue;
          const auto ray = camera.PixelToRay(p);
          if (!ray) continue;
          const double along = ray->dot(centre_mm);
          if (along <= 0.0) continue;
          if ((centre_mm - along * *ray).squaredNorm() < radius_mm * radius_mm) ++lit;
        }
      }
      canvas.at<float>(y, x) += static_cast<float>(amplitude * lit / (supersampling * supersampling));
    }
  }
  return x0 <= x1 && y0 <= y1;
}

// Adds an elongated bright ellipse (a glint off metal): centre, semi-axes (px), angle (rad).
inline void AddGlint(cv::Mat& canvas, const Eigen::Vector2d& centre, double semi_major,
                     double semi_minor, double angle, double amplitude) {
  cv::Mat layer = cv::Mat::zeros(canvas.size(), CV_32F);
  cv::ellipse(layer, cv::Point(static_cast<int>(centre.x() * 16), static_cast<int>(centre.y() * 16)),
              cv::Size(static_cast<int>(semi_major * 16), static_cast<int>(semi_minor * 16)),
              angle * 180.0 / M_PI, 0, 360, cv::Scalar(amplitude), cv::FILLED, cv::LINE_AA, 4);
  canvas += layer;
}

// Blur, background, noise, quantisation.
inline cv::Mat FinishImage(const cv::Mat& canvas, const TestImageStyle& style, std::mt19937& rng) {
  cv::Mat blurred;
  if (style.psf_sigma_px > 0.0) {
    cv::GaussianBlur(canvas, blurred, cv::Size(0, 0), style.psf_sigma_px);
  } else {
    blurred = canvas.clone();
  }
  std::normal_distribution<float> noise(0.0f, static_cast<float>(style.noise_sigma));
  const double scale = style.sixteen_bit ? 257.0 : 1.0;
  const double top = style.sixteen_bit ? 65535.0 : 255.0;
  cv::Mat out(canvas.size(), style.sixteen_bit ? CV_16UC1 : CV_8UC1);
  for (int y = 0; y < canvas.rows; ++y) {
    const float* in = blurred.ptr<float>(y);
    for (int x = 0; x < canvas.cols; ++x) {
      const double v = std::clamp(std::round((style.background + in[x] + noise(rng)) * scale), 0.0, top);
      if (style.sixteen_bit) {
        out.ptr<std::uint16_t>(y)[x] = static_cast<std::uint16_t>(v);
      } else {
        out.ptr<std::uint8_t>(y)[x] = static_cast<std::uint8_t>(v);
      }
    }
  }
  return out;
}

// Camera-frame point at depth `depth_mm` whose projection is the given pixel; nullopt where the
// pixel has no preimage (beyond the lens's fold radius, e.g. the paper's right camera's lower corners).
inline std::optional<Eigen::Vector3d> PointBehindPixel(const CameraModel& camera,
                                                       const Eigen::Vector2d& pixel, double depth_mm) {
  const auto normalized = camera.PixelToNormalized(pixel);
  if (!normalized) return std::nullopt;
  return Eigen::Vector3d(normalized->x(), normalized->y(), 1.0) * depth_mm;
}

}  // namespace nir::testing
