// Renders one camera's view of retro-reflective marker spheres (and specular glints) by exact ray
// casting through the distorted lens: every pixel is supersampled (s x s rays through the lens model,
// LensRayCache), each ray is intersected with every nearby sphere and the nearest hit wins, so spheres
// occlude each other. Radiance of a retro-reflective sphere lit from beside the lens: proportional to the
// irradiance (1/distance^2 from the illuminator at the camera) and falling off toward the limb as
// cos(theta)^k, theta the angle between the surface normal and the line of sight (retro-reflective
// bead sheeting loses efficiency with entrance angle: e.g. 3M Scotchlite data; NDI sphere images in
// Wiles, Thompson & Frantz 2004, "Accuracy assessment and interpretation for optical tracking systems").
// The optics' point spread function is a Gaussian (sigma in pixels) applied to the rendered signal; the
// sensor (sensor_model.h) adds background, noise, saturation and quantization.
// Only windows around the markers are ray cast: the rest of the frame is background.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "Geometry/camera_model.h"
#include "Simulation/lens_ray_cache.h"
#include "Simulation/sensor_model.h"

namespace nir {

struct RenderSphere {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // tracker frame, mm
  double radius_mm = 5.75;                           // NDI passive sphere: 11.5 mm diameter
  // Tracker-frame unit vector of the plate's normal: the sphere is hidden from cameras behind the plate.
  std::optional<Eigen::Vector3d> facing;
  double reflectance = 1.0;                          // relative to a new NDI sphere
};

// A specular reflection of the illuminators on metal: bright, elongated, irregular.
struct RenderGlint {
  Eigen::Vector3d start = Eigen::Vector3d::Zero();   // tracker frame, mm
  Eigen::Vector3d end = Eigen::Vector3d::Zero();
  double width_mm = 1.5;                             // full width at half maximum
  double peak_fraction = 1.5;                        // peak signal / full well (above 1 saturates)
  std::uint64_t shape_seed = 0;                      // fixes the irregular profile
};

struct RenderParameters {
  int supersampling = 4;                 // rays per pixel along each axis (>= 4 recommended)
  double psf_sigma_px = 0.6;             // Gaussian PSF of lens and pixel crosstalk, pixels
  double limb_darkening_exponent = 1.0;  // k in cos(theta)^k
  double min_visible_fraction = 0.95;    // truth: a marker counts as visible if this much is unoccluded
};
RenderParameters ParseRenderParameters(const nlohmann::json& json, const std::string& where = "render");
nlohmann::json RenderParametersToJson(const RenderParameters& parameters);

struct SphereViewTruth {
  // Seen: facing this camera, whole silhouette inside the image and the lens's one-to-one region, and
  // at least min_visible_fraction of it not hidden by nearer spheres.
  bool visible = false;
  bool facing = true;                         // the camera is on the facing side of the plate
  bool in_image = false;                      // whole silhouette in the image and lens domain
  bool drawn = false;                         // at least one sample of it was rendered
  std::optional<Eigen::Vector2d> centre_px;   // projection of the centre (distorted pixel) if in image
  double unoccluded_fraction = 0.0;           // drawn samples / samples it would cover alone
};

struct ViewRender {
  cv::Mat image;                              // CV_8UC1 or CV_16UC1 (sensor bit depth)
  std::vector<SphereViewTruth> spheres;       // one per input sphere, same order
};

// One camera. Reuse it across frames: it caches lens rays. Not thread-safe (one per thread).
class SphereRenderer {
 public:
  SphereRenderer(const CameraModel& camera, const SensorParameters& sensor,
                 const RenderParameters& render = {});

  // camera_from_tracker: identity for the left camera, right_from_left for the right one.
  ViewRender Render(const Eigen::Isometry3d& camera_from_tracker, const std::vector<RenderSphere>& spheres,
                    const std::vector<RenderGlint>& glints, std::uint64_t noise_seed);
  // The scene signal in electrons, as non-overlapping patches, before the sensor.
  std::vector<SignalPatch> RenderSignal(const Eigen::Isometry3d& camera_from_tracker,
                                        const std::vector<RenderSphere>& spheres,
                                        const std::vector<RenderGlint>& glints,
                                        std::vector<SphereViewTruth>* truth);

  const CameraModel& camera() const { return rays_.camera(); }
  const SensorModel& sensor() const { return sensor_; }
  const RenderParameters& render_parameters() const { return render_; }
  LensRayCache& rays() { return rays_; }

 private:
  LensRayCache rays_;
  SensorModel sensor_;
  RenderParameters render_;
};

// Convenience: one view with a fresh renderer (slower: the lens rays are not cached between calls).
ViewRender RenderView(const CameraModel& camera, const Eigen::Isometry3d& camera_from_tracker,
                      const std::vector<RenderSphere>& spheres, const std::vector<RenderGlint>& glints,
                      const SensorParameters& sensor, const RenderParameters& render,
                      std::uint64_t noise_seed);

// Gaussian PSF blur of a signal patch in place (used by other renderers, e.g. boards).
void ApplyPointSpreadFunction(cv::Mat& electrons, double sigma_px);
// Pixels the PSF spreads signal beyond an object's edge.
int PointSpreadMargin(double sigma_px);

}  // namespace nir
