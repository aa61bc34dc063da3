#include "Simulation/sphere_renderer.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>
#include <opencv2/imgproc.hpp>

#include "Geometry/stereo_rig.h"
#include "Testing/golden_file.h"

namespace nir {
namespace {

// A noise-free linear sensor: 1 DN per electron, no background, 16-bit.
SensorParameters ExactSensor() {
  SensorParameters p;
  p.bit_depth = 16;
  p.full_well_e = 65535;
  p.gain_e_per_dn = 1.0;
  p.read_noise_e = 0;
  p.black_level_dn = 0;
  p.background_e = 0;
  p.background_gradient = 0;
  p.marker_peak_fraction = 0.4;
  p.noise = false;
  return p;
}

// Intensity centroid of the image in a window (OpenCV moments, pixel centres at integers).
Eigen::Vector2d Centroid(const cv::Mat& image, const cv::Rect& window) {
  cv::Mat patch;
  image(window & cv::Rect(0, 0, image.cols, image.rows)).convertTo(patch, CV_64F);
  const cv::Moments m = cv::moments(patch, false);
  const cv::Rect clipped = window & cv::Rect(0, 0, image.cols, image.rows);
  return {clipped.x + m.m10 / m.m00, clipped.y + m.m01 / m.m00};
}

// Point at `depth_mm` (camera z) seen at pixel `pixel` through the lens.
Eigen::Vector3d PointAtPixel(const CameraModel& camera, const Eigen::Vector2d& pixel, double depth_mm) {
  const auto normalized = camera.PixelToNormalized(pixel);
  EXPECT_TRUE(normalized.has_value());
  return Eigen::Vector3d(normalized->x(), normalized->y(), 1.0) * depth_mm;
}

// The exact intensity centroid of a sphere's image, integrated forward (independently of the renderer's
// backward ray casting): over a fine grid of normalized coordinates x, weight = radiance along the ray
// (cos(theta), limb exponent 1) times the lens map's area scale |det d(pixel)/dx|, position = pixel(x).
Eigen::Vector2d ForwardCentroid(const CameraModel& camera, const Eigen::Vector3d& centre, double radius) {
  const double x0 = centre.x() / centre.z(), y0 = centre.y() / centre.z();
  const double half = 1.2 * radius / (centre.norm() - radius);
  const int n = 400;
  const double h = 2.0 * half / n;
  const Eigen::Matrix2d k = camera.camera_matrix().topLeftCorner<2, 2>();
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double total = 0.0;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      const Eigen::Vector2d x(x0 - half + i * h, y0 - half + j * h);
      const Eigen::Vector3d d(x.x(), x.y(), 1.0);
      const double b = d.dot(centre), dd = d.squaredNorm();
      const double disc = b * b - dd * (centre.squaredNorm() - radius * radius);
      if (disc <= 0) continue;
      const double t = (b - std::sqrt(disc)) / dd;
      const double cos_theta = -((t * d - centre) / radius).dot(d) / std::sqrt(dd);
      const double weight = cos_theta * std::abs((k * camera.DistortJacobian(x)).determinant());
      sum += weight * camera.NormalizedToPixel(x);
      total += weight;
    }
  }
  return sum / total;
}

// With noise off, the intensity centroid of a rendered sphere agrees with the projection of its centre
// to 0.02 px across the frame at 1.2 and 2.0 m, except in the corners of the paper's right lens: its
// k3 = -10.3 bends the image of a 17-px sphere enough there that the true image centroid lies up to
// 0.06 px from the projected centre (a physical effect, which the forward integral reproduces). Everywhere
// the rendering matches the forward-integrated image centroid to 0.005 px.
TEST(SphereRenderer, NoiseFreeCentroidMatchesProjectionAcrossTheFrame) {
  const StereoRig rig = PaperRig();
  for (int side = 0; side < 2; ++side) {
    const CameraModel& camera = side == 0 ? rig.left : rig.right;
    const Eigen::Isometry3d camera_from_tracker =
        side == 0 ? Eigen::Isometry3d::Identity() : rig.right_from_left;
    SphereRenderer renderer(camera, ExactSensor());
    for (double depth : {1200.0, 2000.0}) {
      for (double fu : {0.06, 0.3, 0.5, 0.7, 0.94}) {
        for (double fv : {0.07, 0.5, 0.93}) {
          const Eigen::Vector2d target(fu * (camera.width() - 1), fv * (camera.height() - 1));
          const Eigen::Vector3d centre_camera = PointAtPixel(camera, target, depth);
          RenderSphere sphere;
          sphere.centre = camera_from_tracker.inverse() * centre_camera;
          const ViewRender view = renderer.Render(camera_from_tracker, {sphere}, {}, 1);
          ASSERT_EQ(view.spheres.size(), 1u);
          ASSERT_TRUE(view.spheres[0].visible) << "side " << side << " at " << target.transpose();
          ASSERT_TRUE(view.spheres[0].centre_px.has_value());
          EXPECT_LT((*view.spheres[0].centre_px - target).norm(), 1e-6);
          const Eigen::Vector2d centroid = Centroid(
              view.image,
              cv::Rect(static_cast<int>(target.x()) - 20, static_cast<int>(target.y()) - 20, 41, 41));
          const std::string where = "side " + std::to_string(side) + " depth " + std::to_string(depth) +
                                    " at " + std::to_string(target.x()) + "," + std::to_string(target.y());
          const bool right_lens_corner = side == 1 && fu != 0.5 && fu != 0.3 && fu != 0.7 && fv != 0.5;
          if (!right_lens_corner) EXPECT_LT((centroid - target).norm(), 0.02) << where;
          const Eigen::Vector2d exact = ForwardCentroid(camera, centre_camera, sphere.radius_mm);
          EXPECT_LT((centroid - exact).norm(), 0.005) << where;
        }
      }
    }
  }
}

TEST(SphereRenderer, NearerSphereOccludesFartherOne) {
  const StereoRig rig = PaperRig();
  SphereRenderer renderer(rig.left, ExactSensor());
  RenderSphere near_sphere, far_sphere;
  near_sphere.centre = Eigen::Vector3d(0, 0, 1300);
  far_sphere.centre = Eigen::Vector3d(4, 0, 1600);  // behind, a little to the side: mostly hidden
  const ViewRender both = renderer.Render(Eigen::Isometry3d::Identity(), {near_sphere, far_sphere}, {}, 1);
  EXPECT_TRUE(both.spheres[0].visible);
  EXPECT_NEAR(both.spheres[0].unoccluded_fraction, 1.0, 1e-12);
  EXPECT_FALSE(both.spheres[1].visible);
  EXPECT_LT(both.spheres[1].unoccluded_fraction, 0.5);
  EXPECT_GT(both.spheres[1].unoccluded_fraction, 0.0);
  // The pixel at the near sphere's centre shows the near sphere's brightness, not the sum.
  const ViewRender near_only = renderer.Render(Eigen::Isometry3d::Identity(), {near_sphere}, {}, 1);
  const cv::Point centre(static_cast<int>(std::lround(both.spheres[0].centre_px->x())),
                         static_cast<int>(std::lround(both.spheres[0].centre_px->y())));
  EXPECT_EQ(both.image.at<std::uint16_t>(centre), near_only.image.at<std::uint16_t>(centre));
  // Swapping depths swaps who is hidden.
  near_sphere.centre.z() = 1700;
  const ViewRender swapped = renderer.Render(Eigen::Isometry3d::Identity(), {near_sphere, far_sphere}, {}, 1);
  EXPECT_FALSE(swapped.spheres[0].visible);
  EXPECT_TRUE(swapped.spheres[1].visible);
}

TEST(SphereRenderer, HiddenFromBehindItsPlateAndBrighterWhenNearer) {
  const StereoRig rig = PaperRig();
  SphereRenderer renderer(rig.left, ExactSensor());
  RenderSphere sphere;
  sphere.centre = Eigen::Vector3d(0, 0, 1500);
  sphere.facing = Eigen::Vector3d(0, 0, 1);  // plate normal away from the camera
  ViewRender view = renderer.Render(Eigen::Isometry3d::Identity(), {sphere}, {}, 1);
  EXPECT_FALSE(view.spheres[0].facing);
  EXPECT_FALSE(view.spheres[0].visible);
  double max_value = 0;
  cv::minMaxLoc(view.image, nullptr, &max_value);
  EXPECT_EQ(max_value, 0.0);
  sphere.facing = Eigen::Vector3d(0, 0, -1);
  view = renderer.Render(Eigen::Isometry3d::Identity(), {sphere}, {}, 1);
  EXPECT_TRUE(view.spheres[0].visible);
  double far_peak = 0, near_peak = 0;
  cv::minMaxLoc(view.image, nullptr, &far_peak);
  sphere.centre.z() = 1200;
  view = renderer.Render(Eigen::Isometry3d::Identity(), {sphere}, {}, 1);
  cv::minMaxLoc(view.image, nullptr, &near_peak);
  EXPECT_GT(near_peak, far_peak * 1.3);  // (1500/1200)^2 = 1.56 before the PSF
  // Limb darkening: the edge of the disc is dimmer than its centre.
  const auto& c = *view.spheres[0].centre_px;
  const int radius_px = static_cast<int>(rig.left.focal_px() * 5.75 / 1200);
  EXPECT_LT(view.image.at<std::uint16_t>(static_cast<int>(c.y()), static_cast<int>(c.x()) + radius_px - 2),
            0.8 * near_peak);
}

TEST(SphereRenderer, FoldedAndOutOfFrameSpheresAreNotVisible) {
  const StereoRig rig = PaperRig();
  SphereRenderer renderer(rig.right, ExactSensor());
  // Far outside the right lens's fold radius, where its polynomial (k3 = -10.3) would map it back into
  // the image: neither drawn nor visible.
  const double r = rig.right.fold_radius() * 1.3;
  RenderSphere folded;
  folded.centre = Eigen::Vector3d(r * 1500 * 0.8, r * 1500 * 0.6, 1500);
  const Eigen::Vector2d folded_pixel = rig.right.NormalizedToPixel(folded.centre.head<2>() / 1500);
  ViewRender view = renderer.Render(Eigen::Isometry3d::Identity(), {folded}, {}, 1);
  EXPECT_FALSE(view.spheres[0].visible);
  EXPECT_FALSE(view.spheres[0].drawn);
  double max_value = 0;
  cv::minMaxLoc(view.image, nullptr, &max_value);
  EXPECT_EQ(max_value, 0.0) << "folded image would be at " << folded_pixel.transpose();
  // Half out of the frame: drawn, but not visible in the truth.
  RenderSphere edge;
  edge.centre = PointAtPixel(rig.right, Eigen::Vector2d(0.0, 500.0), 1500);
  view = renderer.Render(Eigen::Isometry3d::Identity(), {edge}, {}, 1);
  EXPECT_TRUE(view.spheres[0].drawn);
  EXPECT_FALSE(view.spheres[0].visible);
}

TEST(SphereRenderer, SameSeedSameImageDifferentSeedDifferentNoise) {
  const StereoRig rig = PaperRig();
  SensorParameters sensor;  // defaults: noisy 8-bit
  RenderSphere sphere;
  sphere.centre = Eigen::Vector3d(50, 20, 1500);
  RenderGlint glint;
  glint.start = Eigen::Vector3d(-100, 0, 1400);
  glint.end = Eigen::Vector3d(-80, 10, 1400);
  SphereRenderer a(rig.left, sensor), b(rig.left, sensor);
  const cv::Mat first = a.Render(Eigen::Isometry3d::Identity(), {sphere}, {glint}, 7).image;
  const cv::Mat again = b.Render(Eigen::Isometry3d::Identity(), {sphere}, {glint}, 7).image;
  const cv::Mat other = a.Render(Eigen::Isometry3d::Identity(), {sphere}, {glint}, 8).image;
  ASSERT_EQ(first.type(), CV_8UC1);
  EXPECT_EQ(cv::norm(first, again, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(first, other, cv::NORM_L1), 0.0);
  // The glint saturates somewhere; the background stays dark.
  double max_value = 0;
  cv::minMaxLoc(first, nullptr, &max_value);
  EXPECT_EQ(max_value, 255.0);
  EXPECT_LT(cv::mean(first)[0], 12.0);
}

// Bit-identity guard of the renderer: a fixed scene (a sphere partly hidden behind a nearer one, one
// behind its plate, one half out of the frame, a dimmer one, two glints, one of them overlapping a
// sphere's window so that their clusters merge) in both cameras of the paper's rig, sensor noise on.
// Its signal patches (float electrons, before the sensor), images and truth must stay exactly those in
// testdata/sphere_render.golden. That file was recorded from the renderer before RenderSignal was split
// into steps, with  NIR_WRITE_GOLDEN=1 nir_simulation_tests --gtest_filter=SphereRenderer.FixedSceneRendersAsRecorded
// Any changed electron count, pixel or truth field fails the test; record again only for an intended
// change of the rendering.
TEST(SphereRenderer, FixedSceneRendersAsRecorded) {
  const StereoRig rig = PaperRig();
  std::vector<RenderSphere> spheres(6);
  spheres[0].centre = Eigen::Vector3d(0, 0, 1300);
  spheres[0].facing = Eigen::Vector3d(0, 0, -1);
  spheres[1].centre = Eigen::Vector3d(4, 0, 1600);                // mostly hidden by sphere 0
  spheres[2].centre = Eigen::Vector3d(60, -40, 1500);
  spheres[2].facing = Eigen::Vector3d(0, 0, 1);                   // behind its plate
  spheres[3].centre = PointAtPixel(rig.left, Eigen::Vector2d(2.0, 300.0), 1500);  // half out of the frame
  spheres[4].centre = Eigen::Vector3d(-120, 80, 1800);
  spheres[4].reflectance = 0.6;
  spheres[5].centre = Eigen::Vector3d(150, 120, 1450);
  spheres[5].radius_mm = 7.0;
  std::vector<RenderGlint> glints(2);
  glints[0].start = Eigen::Vector3d(-100, 0, 1400);
  glints[0].end = Eigen::Vector3d(-80, 10, 1400);
  glints[0].shape_seed = 3;
  glints[1].start = Eigen::Vector3d(-135, 70, 1790);              // across sphere 4's window
  glints[1].end = Eigen::Vector3d(-110, 92, 1790);
  glints[1].width_mm = 2.0;
  glints[1].peak_fraction = 0.8;
  glints[1].shape_seed = 11;
  std::ostringstream out;
  out.precision(17);
  for (int side = 0; side < 2; ++side) {
    const char* name = side == 0 ? "left" : "right";
    const Eigen::Isometry3d camera_from_tracker = side == 0 ? Eigen::Isometry3d::Identity() : rig.right_from_left;
    SphereRenderer renderer(side == 0 ? rig.left : rig.right, SensorParameters{});
    std::vector<SphereViewTruth> truth;
    const std::vector<SignalPatch> patches = renderer.RenderSignal(camera_from_tracker, spheres, glints, &truth);
    for (const SignalPatch& patch : patches)
      out << name << " patch at " << patch.rect.x << "," << patch.rect.y << " " << ImageFingerprint(patch.electrons)
          << "\n";
    const ViewRender view = renderer.Render(camera_from_tracker, spheres, glints, 17 + side);
    out << name << " image " << ImageFingerprint(view.image) << "\n";
    for (std::size_t i = 0; i < view.spheres.size(); ++i) {
      const SphereViewTruth& t = view.spheres[i];
      out << name << " sphere " << i << " visible " << t.visible << " facing " << t.facing << " in_image "
          << t.in_image << " drawn " << t.drawn << " unoccluded " << t.unoccluded_fraction << " centre ";
      if (t.centre_px) out << t.centre_px->x() << " " << t.centre_px->y() << "\n";
      else out << "none\n";
    }
  }
  ExpectMatchesGolden(std::string(NIR_TEST_GOLDEN_DIR) + "/sphere_render.golden", out.str());
}

TEST(SensorModel, NoiseStatisticsFollowThePhysics) {
  SensorParameters p;
  p.bit_depth = 12;
  p.full_well_e = 20000;
  p.read_noise_e = 10;
  p.black_level_dn = 50;
  p.background_e = 0;
  p.background_gradient = 0;
  SensorModel sensor(p, 256, 256);
  const double gain = p.full_well_e / 4095.0;
  const double signal_e = 5000;
  const cv::Mat flat(256, 256, CV_32FC1, cv::Scalar(signal_e));
  const cv::Mat image = sensor.ExposeFull(flat, 3);
  ASSERT_EQ(image.type(), CV_16UC1);
  cv::Scalar mean, stddev;
  cv::meanStdDev(image, mean, stddev);
  // EMVA 1288: mean = black + signal / K; variance = (signal + read^2) / K^2 (+ 1/12 quantization).
  EXPECT_NEAR(mean[0], 50 + signal_e / gain, 0.2);
  const double expected_sigma = std::sqrt((signal_e + 100.0) / (gain * gain) + 1.0 / 12.0);
  EXPECT_NEAR(stddev[0], expected_sigma, 0.03 * expected_sigma);
  // Saturation at the full well: the top DN.
  const cv::Mat bright(256, 256, CV_32FC1, cv::Scalar(3 * p.full_well_e));
  double min_value = 0;
  cv::minMaxLoc(sensor.ExposeFull(bright, 3), &min_value);
  EXPECT_GE(min_value, 4095 - 2);
}

TEST(SensorModel, RejectsBadParametersNamingTheKey) {
  try {
    ParseSensorParameters(nlohmann::json{{"bit_depth", 9}});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sensor.bit_depth"), std::string::npos) << e.what();
  }
  try {
    ParseSensorParameters(nlohmann::json{{"read_noise", 3}});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sensor.read_noise"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ParseSensorParameters(nlohmann::json{{"read_noise_e", 3}}).read_noise_e, 3.0);
}

}  // namespace
}  // namespace nir
