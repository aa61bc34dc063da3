// Sphere and glint rendering by ray casting through the lens model (see sphere_renderer.h). Ray-sphere
// intersection: the quadratic |t d - c|^2 = R^2 (e.g. Pharr, Jakob & Humphreys, "Physically Based
// Rendering", 3rd ed., sec. 3.2.2); the nearer root of the nearest sphere is the visible surface.
#include "Simulation/sphere_renderer.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace nir {
namespace {

struct SphereInView {
  int index = -1;             // into the input list
  Eigen::Vector3d centre;     // camera frame
  double radius, radius2, centre_dot_minus_r2;
  double peak_e;
  cv::Rect pixels;            // pixels its silhouette may touch
};

struct GlintBlob {
  double u, v, sigma, amplitude_e;
};

struct GlintInView {
  std::vector<GlintBlob> blobs;
  cv::Rect pixels;
};

struct Cluster {
  cv::Rect rect;
  std::vector<int> spheres;  // into the SphereInView list
  std::vector<int> glints;   // into the GlintInView list
};

cv::Rect BoundingRect(double u0, double v0, double u1, double v1, int margin) {
  const int x0 = static_cast<int>(std::floor(u0)) - margin, y0 = static_cast<int>(std::floor(v0)) - margin;
  const int x1 = static_cast<int>(std::ceil(u1)) + margin, y1 = static_cast<int>(std::ceil(v1)) + margin;
  return cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
}

// Merges overlapping rectangles until none overlap; each cluster keeps its members.
std::vector<Cluster> MergeIntoClusters(std::vector<Cluster> clusters) {
  bool merged = true;
  while (merged) {
    merged = false;
    for (std::size_t i = 0; i < clusters.size() && !merged; ++i) {
      for (std::size_t j = i + 1; j < clusters.size(); ++j) {
        if ((clusters[i].rect & clusters[j].rect).empty()) continue;
        clusters[i].rect |= clusters[j].rect;
        clusters[i].spheres.insert(clusters[i].spheres.end(), clusters[j].spheres.begin(),
                                   clusters[j].spheres.end());
        clusters[i].glints.insert(clusters[i].glints.end(), clusters[j].glints.begin(),
                                  clusters[j].glints.end());
        clusters.erase(clusters.begin() + static_cast<long>(j));
        merged = true;
        break;
      }
    }
  }
  return clusters;
}

double LimbFactor(double cos_theta, double exponent) {
  if (cos_theta <= 0.0) return 0.0;
  if (exponent == 1.0) return cos_theta;
  if (exponent == 0.5) return std::sqrt(cos_theta);
  if (exponent == 0.0) return 1.0;
  return std::pow(cos_theta, exponent);
}

// Where a sphere's silhouette falls: the pixel bounds of a ring of rays on its silhouette cone
// (half-angle asin(R / D) about the centre direction), and how many of them the lens maps one-to-one
// and into the image.
struct SilhouetteBounds {
  double u0 = 1e30, v0 = 1e30, u1 = -1e30, v1 = -1e30;
  int in_domain = 0, inside = 0;
  static constexpr int kRing = 24;
};

SilhouetteBounds TraceSilhouette(const CameraModel& camera, const Eigen::Vector3d& c, double radius,
                                 double distance) {
  SilhouetteBounds bounds;
  const Eigen::Vector3d axis = c / distance;
  const Eigen::Vector3d e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
  const double alpha = std::asin(radius / distance);
  for (int k = 0; k < SilhouetteBounds::kRing; ++k) {
    const double phi = 2.0 * M_PI * k / SilhouetteBounds::kRing;
    const Eigen::Vector3d dir =
        std::cos(alpha) * axis + std::sin(alpha) * (std::cos(phi) * e1 + std::sin(phi) * e2);
    if (dir.z() <= 1e-9) continue;
    const Eigen::Vector2d xn = dir.head<2>() / dir.z();
    if (!camera.InLensDomain(xn)) continue;
    ++bounds.in_domain;
    const Eigen::Vector2d px = camera.NormalizedToPixel(xn);
    if (camera.InImage(px, 1.0)) ++bounds.inside;
    bounds.u0 = std::min(bounds.u0, px.x()), bounds.v0 = std::min(bounds.v0, px.y());
    bounds.u1 = std::max(bounds.u1, px.x()), bounds.v1 = std::max(bounds.v1, px.y());
  }
  return bounds;
}

// The sphere in this camera and the pixels it may touch; nullopt when it is not drawn (behind its
// plate, behind or around the camera, outside the lens domain or the image). Fills the truth's
// facing, centre_px and in_image.
std::optional<SphereInView> PlaceSphere(const CameraModel& camera, const SensorParameters& sensor,
                                        const Eigen::Isometry3d& camera_from_tracker,
                                        const RenderSphere& sphere, SphereViewTruth& truth) {
  const Eigen::Vector3d c = camera_from_tracker * sphere.centre;
  const double radius = sphere.radius_mm;
  const double distance = c.norm();
  if (sphere.facing) {
    const Eigen::Vector3d facing = camera_from_tracker.linear() * *sphere.facing;
    truth.facing = facing.dot(-c) > 0.0;
    if (!truth.facing) return std::nullopt;  // behind its plate: hidden, not drawn
  }
  if (!(radius > 0.0) || c.z() <= radius || distance <= 1.001 * radius) return std::nullopt;
  truth.centre_px = camera.Project(c);
  const SilhouetteBounds b = TraceSilhouette(camera, c, radius, distance);
  if (b.in_domain == 0) return std::nullopt;
  truth.in_image = b.inside == SilhouetteBounds::kRing && truth.centre_px.has_value();
  // Where part of the silhouette lies beyond the fold radius, widen the window generously.
  const double widen = b.in_domain < SilhouetteBounds::kRing ? std::max(b.u1 - b.u0, b.v1 - b.v0) + 2.0 : 1.0;
  const cv::Rect image_rect(0, 0, camera.width(), camera.height());
  const cv::Rect pixels = BoundingRect(b.u0 - widen, b.v0 - widen, b.u1 + widen, b.v1 + widen, 1) & image_rect;
  if (pixels.empty()) return std::nullopt;
  SphereInView view;
  view.centre = c;
  view.radius = radius;
  view.radius2 = radius * radius;
  view.centre_dot_minus_r2 = c.squaredNorm() - radius * radius;
  view.peak_e = sensor.MarkerPeakElectrons(distance) * sphere.reflectance;
  view.pixels = pixels;
  return view;
}

// Glints: a chain of elongated Gaussian blobs along the projected segment, with an irregular
// (seeded random-walk) brightness and a small lateral wobble. nullopt when no blob is in the image.
std::optional<GlintInView> PlaceGlint(const CameraModel& camera, const Eigen::Isometry3d& camera_from_tracker,
                                      const RenderGlint& glint, double full_well, int psf_margin) {
  const Eigen::Vector3d a = camera_from_tracker * glint.start, b = camera_from_tracker * glint.end;
  const auto pa = camera.Project(a, -20.0), pb = camera.Project(b, -20.0);
  if (!pa || !pb) return std::nullopt;
  const double depth = 0.5 * (a.z() + b.z());
  const double sigma = std::max(0.4, camera.focal_px() * glint.width_mm / depth / 2.3548);
  const double length_px = (*pb - *pa).norm();
  const int count = std::max(2, static_cast<int>(std::ceil(length_px / (0.5 * sigma))) + 1);
  const double spacing = length_px / (count - 1);
  // Amplitude per blob such that a straight chain peaks at peak_fraction * full well.
  const double per_blob = glint.peak_fraction * full_well * std::min(1.0, spacing / (sigma * std::sqrt(2.0 * M_PI)));
  const Eigen::Vector2d along = length_px > 0 ? Eigen::Vector2d((*pb - *pa) / length_px) : Eigen::Vector2d(1, 0);
  const Eigen::Vector2d across(-along.y(), along.x());
  std::uint64_t state = MixSeed(glint.shape_seed, 0x611A7ull);
  auto uniform = [&state] { return static_cast<double>(SplitMix64(state) >> 11) * 0x1.0p-53; };
  GlintInView view;
  double brightness = 0.7 + 0.3 * uniform(), wobble = 0.0;
  double u0 = 1e30, v0 = 1e30, u1 = -1e30, v1 = -1e30;
  for (int k = 0; k < count; ++k) {
    const double t = count > 1 ? static_cast<double>(k) / (count - 1) : 0.0;
    const Eigen::Vector3d point3 = a + t * (b - a);
    auto p = camera.Project(point3, -20.0);
    if (!p) continue;
    brightness = std::clamp(brightness + 0.25 * (uniform() - 0.5), 0.3, 1.0);
    wobble = std::clamp(wobble + 0.3 * sigma * (uniform() - 0.5), -sigma, sigma);
    const Eigen::Vector2d centre = *p + wobble * across;
    view.blobs.push_back({centre.x(), centre.y(), sigma * (0.8 + 0.4 * uniform()), per_blob * brightness});
    u0 = std::min(u0, centre.x()), v0 = std::min(v0, centre.y());
    u1 = std::max(u1, centre.x()), v1 = std::max(v1, centre.y());
  }
  if (view.blobs.empty()) return std::nullopt;
  const int margin = static_cast<int>(std::ceil(3.6 * sigma)) + psf_margin;
  view.pixels = BoundingRect(u0, v0, u1, v1, margin) & cv::Rect(0, 0, camera.width(), camera.height());
  if (view.pixels.empty()) return std::nullopt;
  return view;
}

// Per sphere in view: samples where it is the nearest hit (drawn) and where its silhouette covers the
// sample whether or not a nearer sphere hides it (alone); their ratio is the unoccluded fraction.
struct SampleCounts {
  explicit SampleCounts(std::size_t spheres) : drawn(spheres, 0), alone(spheres, 0) {}
  std::vector<long> drawn, alone;
};

// The radiance of one ray d (camera frame, z = 1): the nearest sphere it hits, limb-darkened; 0 if none.
double SampleRadiance(const Eigen::Vector3d& d, const std::vector<const SphereInView*>& candidates,
                      const SphereInView* first, double limb, SampleCounts& counts) {
  const double dd = d.squaredNorm();
  double best_t = 1e300;
  const SphereInView* best = nullptr;
  for (const SphereInView* sphere : candidates) {
    const double b = d.dot(sphere->centre);
    const double disc = b * b - dd * sphere->centre_dot_minus_r2;
    if (disc <= 0.0) continue;
    const double t = (b - std::sqrt(disc)) / dd;
    if (t <= 0.0) continue;
    ++counts.alone[sphere - first];
    if (t < best_t) best_t = t, best = sphere;
  }
  if (!best) return 0.0;
  ++counts.drawn[best - first];
  // cos(theta) between the outward normal and the direction back to the camera.
  const Eigen::Vector3d normal = (best_t * d - best->centre) / best->radius;
  const double cos_theta = -normal.dot(d) / std::sqrt(dd);
  return best->peak_e * LimbFactor(cos_theta, limb);
}

// Ray casts the cluster's spheres into its patch: s x s rays per pixel through the lens, averaged.
void CastSpheres(const Cluster& cluster, const std::vector<SphereInView>& in_view, LensRayCache& rays,
                 const RenderParameters& render, SampleCounts& counts, cv::Mat& electrons) {
  const int s = render.supersampling;
  const double sample_weight = 1.0 / (s * s);
  std::vector<double> xs(s * s), ys(s * s);
  std::vector<const SphereInView*> candidates;
  for (int v = cluster.rect.y; v < cluster.rect.y + cluster.rect.height; ++v) {
    float* row = electrons.ptr<float>(v - cluster.rect.y) - cluster.rect.x;
    for (int u = cluster.rect.x; u < cluster.rect.x + cluster.rect.width; ++u) {
      candidates.clear();
      for (int k : cluster.spheres)
        if (in_view[k].pixels.contains(cv::Point(u, v))) candidates.push_back(&in_view[k]);
      if (candidates.empty() || !rays.PixelSamples(u, v, s, xs.data(), ys.data())) continue;
      double sum = 0.0;
      for (int q = 0; q < s * s; ++q)
        sum += SampleRadiance(Eigen::Vector3d(xs[q], ys[q], 1.0), candidates, in_view.data(),
                              render.limb_darkening_exponent, counts);
      row[u] = static_cast<float>(sum * sample_weight);
    }
  }
}

// Adds a glint's Gaussian blobs to the patch of its cluster (within 3.5 sigma of each blob).
void AddGlintBlobs(const GlintInView& glint, const cv::Rect& patch_rect, cv::Mat& electrons) {
  for (const GlintBlob& blob : glint.blobs) {
    const double reach = 3.5 * blob.sigma, inv2s2 = 1.0 / (2.0 * blob.sigma * blob.sigma);
    const cv::Rect box =
        BoundingRect(blob.u - reach, blob.v - reach, blob.u + reach, blob.v + reach, 0) & patch_rect;
    for (int v = box.y; v < box.y + box.height; ++v) {
      float* row = electrons.ptr<float>(v - patch_rect.y) - patch_rect.x;
      for (int u = box.x; u < box.x + box.width; ++u) {
        const double r2 = (u - blob.u) * (u - blob.u) + (v - blob.v) * (v - blob.v);
        row[u] += static_cast<float>(blob.amplitude_e * std::exp(-r2 * inv2s2));
      }
    }
  }
}

}  // namespace

int PointSpreadMargin(double sigma_px) { return static_cast<int>(std::ceil(3.0 * sigma_px)) + 1; }

void ApplyPointSpreadFunction(cv::Mat& electrons, double sigma_px) {
  if (sigma_px <= 0.0 || electrons.empty()) return;
  const int half = static_cast<int>(std::ceil(3.0 * sigma_px));
  cv::GaussianBlur(electrons, electrons, cv::Size(2 * half + 1, 2 * half + 1), sigma_px, sigma_px,
                   cv::BORDER_CONSTANT);
}

RenderParameters ParseRenderParameters(const nlohmann::json& json, const std::string& where) {
  if (!json.is_object()) throw std::invalid_argument(where + ": expected an object");
  RenderParameters p;
  for (const auto& [key, value] : json.items()) {
    const std::string name = where + "." + key;
    if (!value.is_number()) throw std::invalid_argument(name + ": expected a number");
    if (key == "supersampling") {
      if (!value.is_number_integer() || value.get<int>() < 1 || value.get<int>() > 16)
        throw std::invalid_argument(name + ": expected an integer in [1, 16]");
      p.supersampling = value.get<int>();
    } else if (key == "psf_sigma_px") {
      p.psf_sigma_px = value.get<double>();
      if (!(p.psf_sigma_px >= 0.0 && p.psf_sigma_px <= 5.0))
        throw std::invalid_argument(name + ": must be in [0, 5]");
    } else if (key == "limb_darkening_exponent") {
      p.limb_darkening_exponent = value.get<double>();
      if (!(p.limb_darkening_exponent >= 0.0 && p.limb_darkening_exponent <= 10.0))
        throw std::invalid_argument(name + ": must be in [0, 10]");
    } else if (key == "min_visible_fraction") {
      p.min_visible_fraction = value.get<double>();
      if (!(p.min_visible_fraction > 0.0 && p.min_visible_fraction <= 1.0))
        throw std::invalid_argument(name + ": must be in (0, 1]");
    } else {
      throw std::invalid_argument(name + ": unknown key");
    }
  }
  return p;
}

nlohmann::json RenderParametersToJson(const RenderParameters& p) {
  return {{"supersampling", p.supersampling},
          {"psf_sigma_px", p.psf_sigma_px},
          {"limb_darkening_exponent", p.limb_darkening_exponent},
          {"min_visible_fraction", p.min_visible_fraction}};
}

SphereRenderer::SphereRenderer(const CameraModel& camera, const SensorParameters& sensor,
                               const RenderParameters& render)
    : rays_(camera), sensor_(sensor, camera.width(), camera.height()), render_(render) {
  if (render_.supersampling < 1) throw std::invalid_argument("render.supersampling must be >= 1");
}

std::vector<SignalPatch> SphereRenderer::RenderSignal(const Eigen::Isometry3d& camera_from_tracker,
                                                      const std::vector<RenderSphere>& spheres,
                                                      const std::vector<RenderGlint>& glints,
                                                      std::vector<SphereViewTruth>* truth_out) {
  const CameraModel& camera = rays_.camera();
  const cv::Rect image_rect(0, 0, camera.width(), camera.height());
  const int psf_margin = PointSpreadMargin(render_.psf_sigma_px);
  std::vector<SphereViewTruth> truth(spheres.size());
  std::vector<SphereInView> in_view;
  std::vector<GlintInView> glints_in_view;
  std::vector<Cluster> clusters;  // one per sphere and glint, then merged where their windows overlap

  for (std::size_t i = 0; i < spheres.size(); ++i) {
    std::optional<SphereInView> view =
        PlaceSphere(camera, sensor_.parameters(), camera_from_tracker, spheres[i], truth[i]);
    if (!view) continue;
    view->index = static_cast<int>(i);
    const cv::Rect& pixels = view->pixels;
    Cluster cluster;
    cluster.rect = cv::Rect(pixels.x - psf_margin, pixels.y - psf_margin, pixels.width + 2 * psf_margin,
                            pixels.height + 2 * psf_margin) & image_rect;
    cluster.spheres = {static_cast<int>(in_view.size())};
    in_view.push_back(*view);
    clusters.push_back(cluster);
  }
  for (const RenderGlint& glint : glints) {
    std::optional<GlintInView> view =
        PlaceGlint(camera, camera_from_tracker, glint, sensor_.parameters().full_well_e, psf_margin);
    if (!view) continue;
    Cluster cluster;
    cluster.rect = view->pixels;
    cluster.glints = {static_cast<int>(glints_in_view.size())};
    glints_in_view.push_back(*view);
    clusters.push_back(cluster);
  }
  clusters = MergeIntoClusters(std::move(clusters));

  SampleCounts counts(in_view.size());
  std::vector<SignalPatch> patches;
  for (const Cluster& cluster : clusters) {
    SignalPatch patch{cluster.rect, cv::Mat::zeros(cluster.rect.size(), CV_32FC1)};
    if (!cluster.spheres.empty()) CastSpheres(cluster, in_view, rays_, render_, counts, patch.electrons);
    for (int g : cluster.glints) AddGlintBlobs(glints_in_view[g], cluster.rect, patch.electrons);
    ApplyPointSpreadFunction(patch.electrons, render_.psf_sigma_px);
    patches.push_back(std::move(patch));
  }

  for (std::size_t k = 0; k < in_view.size(); ++k) {
    SphereViewTruth& t = truth[in_view[k].index];
    t.drawn = counts.drawn[k] > 0;
    t.unoccluded_fraction = counts.alone[k] > 0 ? static_cast<double>(counts.drawn[k]) / counts.alone[k] : 0.0;
    t.visible = t.facing && t.in_image && t.unoccluded_fraction >= render_.min_visible_fraction;
  }
  if (truth_out) *truth_out = std::move(truth);
  return patches;
}

ViewRender SphereRenderer::Render(const Eigen::Isometry3d& camera_from_tracker,
                                  const std::vector<RenderSphere>& spheres,
                                  const std::vector<RenderGlint>& glints, std::uint64_t noise_seed) {
  ViewRender result;
  const std::vector<SignalPatch> patches = RenderSignal(camera_from_tracker, spheres, glints, &result.spheres);
  result.image = sensor_.Expose(patches, noise_seed);
  return result;
}

ViewRender RenderView(const CameraModel& camera, const Eigen::Isometry3d& camera_from_tracker,
                      const std::vector<RenderSphere>& spheres, const std::vector<RenderGlint>& glints,
                      const SensorParameters& sensor, const RenderParameters& render,
                      std::uint64_t noise_seed) {
  SphereRenderer renderer(camera, sensor, render);
  return renderer.Render(camera_from_tracker, spheres, glints, noise_seed);
}

}  // namespace nir
