// Test and benchmark support (header only, links nir_simulation): views of spheres rendered by the
// simulator's ray caster (Simulation/sphere_renderer.h) with its default sensor, and their truth (the
// projection of each visible sphere centre). Spheres are placed in the camera's own frame.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <random>
#include <vector>

#include "Geometry/camera_model.h"
#include "Simulation/sphere_renderer.h"
#include "Testing/random_draws.h"

namespace nir::testing {

constexpr double kSphereRadiusMm = 5.75;

struct RenderedView {
  cv::Mat image;
  std::vector<Eigen::Vector2d> truth;  // visible whole markers: projections of their centres
  std::vector<Eigen::Vector2d> hidden; // partly hidden or cut spheres: where a detection is false
  std::vector<Eigen::Vector2d> overlapping;  // visible, but whose image runs into a hidden one's
};

// Camera-frame point at depth `depth_mm` seen at `pixel`; nullopt beyond the lens's fold.
inline std::optional<Eigen::Vector3d> PointAtPixel(const CameraModel& camera, const Eigen::Vector2d& pixel,
                                                   double depth_mm) {
  const auto normalized = camera.PixelToNormalized(pixel);
  if (!normalized) return std::nullopt;
  return Eigen::Vector3d(normalized->x(), normalized->y(), 1.0) * depth_mm;
}

inline RenderedView RenderSpheres(SphereRenderer& renderer, const std::vector<RenderSphere>& spheres,
                                  const std::vector<RenderGlint>& glints, std::uint64_t seed) {
  const ViewRender render = renderer.Render(Eigen::Isometry3d::Identity(), spheres, glints, seed);
  RenderedView view;
  view.image = render.image;
  for (const SphereViewTruth& t : render.spheres) {
    if (t.visible && t.centre_px) {
      view.truth.push_back(*t.centre_px);
    } else if (t.drawn && t.centre_px) {
      view.hidden.push_back(*t.centre_px);
    }
  }
  return view;
}

// Spheres at `depth_mm` on a grid over the frame (sub-pixel jitter), none beyond the lens's fold.
inline std::vector<RenderSphere> SphereGrid(const CameraModel& camera, double depth_mm, unsigned seed,
                                            int columns, int rows, double inset_px = 60.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.5, 0.5);
  std::vector<RenderSphere> spheres;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < columns; ++c) {
      const Eigen::Vector2d shift = DrawVector2(jitter, rng);
      const Eigen::Vector2d pixel(inset_px + c * (camera.width() - 2 * inset_px) / std::max(1, columns - 1) + shift.x(),
                                  inset_px + r * (camera.height() - 2 * inset_px) / std::max(1, rows - 1) + shift.y());
      const auto centre = PointAtPixel(camera, pixel, depth_mm);
      if (!centre) continue;
      RenderSphere sphere;
      sphere.centre = *centre;
      sphere.radius_mm = kSphereRadiusMm;
      spheres.push_back(sphere);
    }
  }
  return spheres;
}

// Spheres around the principal point (region 0) or the four corners, 70 px in (region 1).
inline std::vector<RenderSphere> RegionSpheres(const CameraModel& camera, double depth_mm, int region,
                                               unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> offset(-3.0, 3.0);
  std::vector<Eigen::Vector2d> anchors;
  if (region == 0) {
    anchors.push_back({camera.camera_matrix()(0, 2), camera.camera_matrix()(1, 2)});
  } else {
    const double inset = 70.0;
    anchors = {{inset, inset}, {camera.width() - inset, inset}, {inset, camera.height() - inset},
               {camera.width() - inset, camera.height() - inset}};
  }
  std::vector<RenderSphere> spheres;
  for (const auto& anchor : anchors) {
    for (int i = -1; i <= 1; ++i) {
      for (int j = -1; j <= 1; ++j) {
        if (region == 1 && (i + j + 2) % 2 != 0) continue;  // 5 per corner
        const Eigen::Vector2d shift = DrawVector2(offset, rng);
        const Eigen::Vector2d pixel = anchor + Eigen::Vector2d(i * 40.0 + shift.x(), j * 40.0 + shift.y());
        const auto centre = PointAtPixel(camera, pixel, depth_mm);
        if (!centre) continue;
        RenderSphere sphere;
        sphere.centre = *centre;
        sphere.radius_mm = kSphereRadiusMm;
        spheres.push_back(sphere);
      }
    }
  }
  return spheres;
}

// The view the issue times: 3 tools' worth of markers (18) and 4 loose spheres at 1.2-2.0 m, 3 glints,
// and `partly_hidden` pairs of spheres where a nearer one hides part of another.
inline RenderedView ClutteredView(SphereRenderer& renderer, unsigned seed, int partly_hidden = 0) {
  const CameraModel& camera = renderer.camera();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(90.0, camera.width() - 90.0), v(90.0, camera.height() - 90.0);
  std::uniform_real_distribution<double> depth(1200.0, 2000.0), angle(0.0, 2.0 * M_PI);
  std::vector<Eigen::Vector2d> used;
  auto free_spot = [&](double clearance) {
    for (int attempt = 0; attempt < 1000; ++attempt) {
      const Eigen::Vector2d p(u(rng), v(rng));
      bool ok = true;
      for (const auto& q : used) ok = ok && (p - q).norm() > clearance;
      if (ok) {
        used.push_back(p);
        return p;
      }
    }
    return Eigen::Vector2d(u(rng), v(rng));
  };
  std::vector<RenderSphere> spheres;
  for (int i = 0; i < 22; ++i) {
    RenderSphere s;
    s.centre = PointAtPixel(camera, free_spot(50.0), depth(rng)).value();
    spheres.push_back(s);
  }
  for (int i = 0; i < partly_hidden; ++i) {
    const Eigen::Vector2d p = free_spot(50.0);
    const double d = depth(rng);
    RenderSphere back, front;
    back.centre = PointAtPixel(camera, p, d + 100.0).value();
    const double a = angle(rng);
    // The front sphere's image overlaps the back one's by about a third of its diameter.
    const double shift_px = 1.25 * camera.focal_px() * kSphereRadiusMm / d;
    front.centre = PointAtPixel(camera, p + shift_px * Eigen::Vector2d(std::cos(a), std::sin(a)), d).value();
    spheres.push_back(back);
    spheres.push_back(front);
  }
  std::vector<RenderGlint> glints;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d p = free_spot(50.0);
    const double d = depth(rng), a = angle(rng);
    RenderGlint g;
    g.start = PointAtPixel(camera, p, d).value();
    g.end = PointAtPixel(camera, p + 25.0 * Eigen::Vector2d(std::cos(a), std::sin(a)), d).value();
    g.shape_seed = seed * 10 + i;
    glints.push_back(g);
  }
  RenderedView view = RenderSpheres(renderer, spheres, glints, seed);
  // Front spheres of the overlapping pairs are visible, but their blob includes the hidden one's.
  std::vector<Eigen::Vector2d> isolated;
  for (const auto& t : view.truth) {
    bool overlaps = false;
    for (const auto& h : view.hidden) overlaps = overlaps || (t - h).norm() < 25.0;
    (overlaps ? view.overlapping : isolated).push_back(t);
  }
  view.truth = isolated;
  return view;
}

}  // namespace nir::testing
