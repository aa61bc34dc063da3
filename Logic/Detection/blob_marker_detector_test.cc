// Default detector against exactly rendered spheres (test_marker_image.h): accuracy, every rejection
// reason, saturation, 16-bit input, bad input, concurrent calls.
#include "Detection/blob_marker_detector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <thread>

#include "Testing/rendered_views.h"
#include "Testing/test_marker_image.h"
#include "Geometry/stereo_rig.h"

namespace nir {
namespace {

using testing::AddGlint;
using testing::AddSphere;
using testing::FinishImage;
using testing::PointBehindPixel;
using testing::TestImageStyle;

constexpr double kRadiusMm = 5.75;

// Distances from each truth point to the nearest detection (inf when none within 3 px).
std::vector<double> Errors(const ViewDetections& detections, const std::vector<Eigen::Vector2d>& truth) {
  std::vector<double> errors;
  for (const auto& t : truth) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& m : detections.markers) best = std::min(best, (m.pixel - t).norm());
    errors.push_back(best < 3.0 ? best : std::numeric_limits<double>::infinity());
  }
  return errors;
}

double Rms(const std::vector<double>& errors) {
  double sum = 0.0;
  for (double e : errors) sum += e * e;
  return std::sqrt(sum / errors.size());
}

class BlobDetectorTest : public ::testing::Test {
 protected:
  StereoRig rig_ = PaperRig();
  BlobMarkerDetector detector_;
};

// Accuracy on the simulator's renders (default sensor: 8 bits, shot and read noise, PSF 0.6 px).
TEST_F(BlobDetectorTest, FindsEverySphereAccuratelyOverTheWorkingRange) {
  for (const CameraModel* camera : {&rig_.left, &rig_.right}) {
    SphereRenderer renderer(*camera, SensorParameters{});
    for (double depth : {1200.0, 1600.0, 2000.0}) {
      const testing::RenderedView view =
          testing::RenderSpheres(renderer, testing::SphereGrid(*camera, depth, 7, 6, 5), {}, 7);
      ASSERT_GE(view.truth.size(), 26u);
      const ViewDetections detections = detector_.Detect(view.image, *camera);
      const std::vector<double> errors = Errors(detections, view.truth);
      EXPECT_EQ(detections.markers.size(), view.truth.size()) << "depth " << depth;
      for (double e : errors) ASSERT_TRUE(std::isfinite(e)) << "missed a sphere at depth " << depth;
      EXPECT_LT(Rms(errors), 0.03) << "depth " << depth;  // the target
      // The uncertainty estimate is of the right size: per-axis RMS error vs RMS sigma_px.
      double sigma_sq = 0.0;
      for (const auto& m : detections.markers) sigma_sq += m.sigma_px * m.sigma_px;
      const double per_axis_rms = Rms(errors) / std::sqrt(2.0);
      const double rms_sigma = std::sqrt(sigma_sq / detections.markers.size());
      EXPECT_GT(rms_sigma, 0.4 * per_axis_rms) << "depth " << depth;
      EXPECT_LT(rms_sigma, 2.5 * per_axis_rms) << "depth " << depth;
      for (const auto& m : detections.markers) {
        EXPECT_GT(m.sigma_px, 0.0);
        EXPECT_LT(m.sigma_px, 0.05);
        EXPECT_GT(m.circularity, 0.8);
        EXPECT_EQ(m.saturated, m.peak >= 254.0);  // the default exposure saturates below ~1.27 m
        // Undistorted and distorted centres agree through the camera model.
        EXPECT_LT((camera->NormalizedToPixel(m.normalized) - m.pixel).norm(), 1e-6);
      }
    }
  }
}

SensorParameters NoiselessSensor() {
  SensorParameters sensor;
  sensor.noise = false;
  sensor.bit_depth = 12;
  return sensor;
}

TEST_F(BlobDetectorTest, NoiselessCentresAreExactToAHundredthOfAPixel) {
  const CameraModel& camera = rig_.right;  // the strongly distorted lens (k3 = -10.3)
  SphereRenderer renderer(camera, NoiselessSensor());
  const testing::RenderedView view =
      testing::RenderSpheres(renderer, testing::SphereGrid(camera, 1200.0, 3, 6, 5), {}, 3);
  const std::vector<double> errors = Errors(detector_.Detect(view.image, camera), view.truth);
  EXPECT_LT(Rms(errors), 0.01);
}

TEST_F(BlobDetectorTest, LensBiasCorrectionHelpsInTheCorners) {
  const CameraModel& camera = rig_.right;
  SphereRenderer renderer(camera, NoiselessSensor());
  const testing::RenderedView view =
      testing::RenderSpheres(renderer, testing::RegionSpheres(camera, 1200.0, 1, 5), {}, 5);
  BlobDetectorOptions uncorrected;
  uncorrected.correct_distortion_bias = false;
  const double with = Rms(Errors(detector_.Detect(view.image, camera), view.truth));
  const double without = Rms(Errors(BlobMarkerDetector(uncorrected).Detect(view.image, camera), view.truth));
  EXPECT_LT(with, 0.7 * without);
}

TEST_F(BlobDetectorTest, RejectsEachKindOfNonMarkerWithItsReason) {
  const CameraModel& camera = rig_.left;
  cv::Mat canvas = cv::Mat::zeros(camera.height(), camera.width(), CV_32F);
  const double amplitude = 200.0;
  // One good marker.
  AddSphere(canvas, camera, PointBehindPixel(camera, {640, 500}, 1500).value(), kRadiusMm, amplitude, 4);
  // Too small: a sphere far beyond the working range (5 m, 4 px).
  AddSphere(canvas, camera, PointBehindPixel(camera, {300, 200}, 5000).value(), kRadiusMm, amplitude, 4);
  // Too large: a sphere at 0.6 m (34 px).
  AddSphere(canvas, camera, PointBehindPixel(camera, {950, 250}, 600).value(), kRadiusMm, amplitude, 4);
  // Touching the border.
  AddSphere(canvas, camera, PointBehindPixel(camera, {2, 700}, 1500).value(), kRadiusMm, amplitude, 4);
  // Two spheres side by side, touching: one blob.
  AddSphere(canvas, camera, PointBehindPixel(camera, {400, 800}, 1500).value(), kRadiusMm, amplitude, 4);
  AddSphere(canvas, camera, PointBehindPixel(camera, {413.4, 800}, 1500).value(), kRadiusMm, amplitude, 4);
  // A glint: a thin streak.
  AddGlint(canvas, {900, 800}, 14, 2.5, 0.4, amplitude);
  // A sphere with its lower third hidden behind an edge.
  const Eigen::Vector3d hide_below(0.0, 1.0, -(600.0 + 3.0));  // v > 603 dark
  AddSphere(canvas, camera, PointBehindPixel(camera, {1000, 600}, 1500).value(), kRadiusMm, amplitude, 4,
            &hide_below);
  std::mt19937 rng(11);
  const cv::Mat image = FinishImage(canvas, TestImageStyle{}, rng);
  const ViewDetections detections = detector_.Detect(image, camera);

  // The good marker, and the two touching spheres split out of their merged blob.
  ASSERT_EQ(detections.markers.size(), 3u);
  auto marker_near = [&](const Eigen::Vector2d& where, double tolerance) {
    int count = 0;
    for (const auto& m : detections.markers) count += (m.pixel - where).norm() < tolerance;
    return count;
  };
  EXPECT_EQ(marker_near({640, 500}, 0.1), 1);
  EXPECT_EQ(marker_near({400, 800}, 0.15), 1);
  EXPECT_EQ(marker_near({413.4, 800}, 0.15), 1);
  auto reason_at = [&](const Eigen::Vector2d& where) -> std::string {
    for (const auto& r : detections.rejected)
      if ((r.pixel - where).norm() < 12.0) return ToString(r.reason);
    return "none";
  };
  EXPECT_EQ(reason_at({300, 200}), "too_small");
  EXPECT_EQ(reason_at({950, 250}), "too_large");
  EXPECT_EQ(reason_at({3, 700}), "touches_border");
  EXPECT_EQ(reason_at({406.7, 800}), "merged");
  EXPECT_EQ(reason_at({900, 800}), "not_round");
  EXPECT_EQ(reason_at({1000, 599}), "not_round");
}

// Rendered clutter: glints are never reported as markers. A sphere partly hidden behind a nearer one
// merges with it into one blob, reported as merged; each side of it whose edge is a clean arc is still
// a marker, centred by a circle fit: the front sphere (whole edge but the waist) to a few hundredths of
// a pixel, the back one (hidden by about a third, so not in the truth's visible list) within four of its
// reported sigmas.
TEST_F(BlobDetectorTest, RenderedGlintsAreNotMarkersAndMergedPairsAreSplit) {
  const CameraModel& camera = rig_.left;
  SphereRenderer renderer(camera, SensorParameters{});
  int not_round = 0, back_found = 0;
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const testing::RenderedView view = testing::ClutteredView(renderer, seed, 2);
    const ViewDetections detections = detector_.Detect(view.image, camera);
    auto nearest = [&](const Eigen::Vector2d& t) {
      const MarkerObservation* best = nullptr;
      for (const auto& m : detections.markers)
        if (!best || (m.pixel - t).norm() < (best->pixel - t).norm()) best = &m;
      return best;
    };
    for (const auto& t : view.truth) {
      const MarkerObservation* m = nearest(t);
      ASSERT_NE(m, nullptr);
      EXPECT_LT((m->pixel - t).norm(), 0.2) << "seed " << seed << " missed " << t.transpose();
    }
    for (const auto& t : view.overlapping) {
      const MarkerObservation* m = nearest(t);
      ASSERT_NE(m, nullptr);
      EXPECT_LT((m->pixel - t).norm(), 0.05) << "seed " << seed << " front sphere " << t.transpose();
    }
    for (const auto& m : detections.markers) {
      double best = 1e9;
      for (const auto& t : view.truth) best = std::min(best, (m.pixel - t).norm());
      for (const auto& t : view.overlapping) best = std::min(best, (m.pixel - t).norm());
      double back = 1e9;
      for (const auto& t : view.hidden) back = std::min(back, (m.pixel - t).norm());
      if (back < best) {
        ++back_found;
        EXPECT_LT(back, 4.0 * m.sigma_px) << "seed " << seed << " back sphere " << m.pixel.transpose();
      } else {
        EXPECT_LT(best, 0.2) << "seed " << seed << " false detection at " << m.pixel.transpose();
      }
    }
    int merged = 0;
    for (const auto& r : detections.rejected) {
      not_round += r.reason == RejectReason::kNotRound;
      merged += r.reason == RejectReason::kMerged;
    }
    EXPECT_EQ(merged, 2) << "seed " << seed;  // the two overlapping pairs
  }
  EXPECT_GE(not_round, 12);  // the 3 glints of each view
  EXPECT_GE(back_found, 4);  // of 8 back spheres: those with more than half their edge in view
}

// The run-length seed scan and region growing against the pixel-by-pixel reference they replaced
// (run_length_regions = false): the same markers with the same centres, in the same order, and the
// same rejections. Views: clutter with glints and merged pairs; grids at each depth; markers centred
// on and beside the scan's 64- and 256-pixel block borders and its scanned rows; dim markers whose
// brightest pixels barely pass the threshold.
void ExpectSameDetections(const ViewDetections& fast, const ViewDetections& reference, const std::string& what) {
  ASSERT_EQ(fast.markers.size(), reference.markers.size()) << what;
  for (std::size_t i = 0; i < fast.markers.size(); ++i) {
    EXPECT_LT((fast.markers[i].pixel - reference.markers[i].pixel).norm(), 1e-9) << what << " marker " << i;
    EXPECT_NEAR(fast.markers[i].sigma_px, reference.markers[i].sigma_px, 1e-12) << what;
    EXPECT_EQ(fast.markers[i].area_px, reference.markers[i].area_px) << what;
    EXPECT_EQ(fast.markers[i].saturated, reference.markers[i].saturated) << what;
  }
  ASSERT_EQ(fast.rejected.size(), reference.rejected.size()) << what;
  for (std::size_t i = 0; i < fast.rejected.size(); ++i) {
    EXPECT_EQ(fast.rejected[i].reason, reference.rejected[i].reason) << what << " rejection " << i;
    // A region cut off at the pixel limit keeps whichever pixels each fill reached first.
    if (fast.rejected[i].reason == RejectReason::kTooLarge) continue;
    EXPECT_EQ(fast.rejected[i].bounding_box, reference.rejected[i].bounding_box) << what;
    EXPECT_LT((fast.rejected[i].pixel - reference.rejected[i].pixel).norm(), 1e-9) << what;
  }
}

TEST_F(BlobDetectorTest, RunLengthRegionsMatchThePixelByPixelReference) {
  BlobDetectorOptions reference_options;
  reference_options.run_length_regions = false;
  const BlobMarkerDetector reference(reference_options);
  const CameraModel& camera = rig_.left;
  SphereRenderer renderer(camera, SensorParameters{});
  int markers = 0;
  auto compare = [&](const cv::Mat& image, const std::string& what) {
    const ViewDetections fast = detector_.Detect(image, camera);
    ExpectSameDetections(fast, reference.Detect(image, camera), what);
    cv::Mat image16;
    image.convertTo(image16, CV_16U, 257.0);
    ExpectSameDetections(detector_.Detect(image16, camera), reference.Detect(image16, camera), what + " 16-bit");
    markers += static_cast<int>(fast.markers.size());
    return fast;
  };
  for (unsigned seed = 1; seed <= 4; ++seed)
    compare(testing::ClutteredView(renderer, seed, 2).image, "clutter " + std::to_string(seed));
  for (double depth : {1200.0, 1600.0, 2000.0})
    compare(testing::RenderSpheres(renderer, testing::SphereGrid(camera, depth, 3, 7, 6), {}, 5).image,
            "grid at " + std::to_string(depth));
  // Centres on block borders (x = 256, 512, ... and 64 px in between), half a marker either side of
  // them, and on, between and just off the scanned rows (every 4th from row 2).
  std::vector<RenderSphere> borders;
  std::vector<Eigen::Vector2d> border_truth;
  int column = 0;
  for (int x = 128; x <= 1152; x += 64, ++column) {
    const double shift = (column % 3 - 1) * 6.0;  // -6, 0, +6 px
    for (double y : {100.0 + column % 4, 300.5, 520.0 + 0.25 * column, 760.0 + column % 4}) {
      const Eigen::Vector2d pixel(x + shift + (y > 500 ? 0.5 : 0.0), y);
      RenderSphere sphere;
      sphere.centre = *testing::PointAtPixel(camera, pixel, 1800.0);
      sphere.radius_mm = kRadiusMm;
      borders.push_back(sphere);
    }
  }
  const testing::RenderedView border_view = testing::RenderSpheres(renderer, borders, {}, 11);
  const ViewDetections border_fast = compare(border_view.image, "block borders");
  const std::vector<double> border_errors = Errors(border_fast, border_view.truth);
  for (double e : border_errors) EXPECT_LT(e, 0.05) << "a marker at a block border";
  EXPECT_EQ(border_fast.markers.size(), border_view.truth.size());
  // Dim markers: at a fifth and a tenth of the default exposure, far away, many barely above the
  // threshold (some found, some too faint or too small; both detectors alike).
  for (double fraction : {0.14, 0.07}) {
    SensorParameters dim;
    dim.marker_peak_fraction = fraction;
    SphereRenderer dim_renderer(camera, dim);
    for (double depth : {1600.0, 2000.0})
      compare(testing::RenderSpheres(dim_renderer, testing::SphereGrid(camera, depth, 4, 7, 6), {}, 6).image,
              "dim " + std::to_string(fraction) + " at " + std::to_string(depth));
    compare(testing::RenderSpheres(dim_renderer, borders, {}, 12).image, "dim at block borders");
  }
  EXPECT_GT(markers, 300);
}

// Detection in windows against the whole image's: every marker whose blob lies inside a window is
// reported exactly as Detect reports it (centre, sigma, area), nothing is reported that Detect does
// not report, and markers far from every window are not reported. Windows around every other
// marker of clutter (glints, merged pairs) and grid views, 8- and 16-bit; no window gives nothing and
// the whole image gives Detect's list in Detect's order.
TEST_F(BlobDetectorTest, WindowsReportTheirMarkersExactlyAsTheWholeImage) {
  const CameraModel& camera = rig_.left;
  SphereRenderer renderer(camera, SensorParameters{});
  int inside = 0, outside = 0;
  auto check = [&](const cv::Mat& image, const std::string& what) {
    const ViewDetections whole = detector_.Detect(image, camera);
    std::vector<cv::Rect> windows;
    std::vector<const MarkerObservation*> chosen;
    for (std::size_t i = 0; i < whole.markers.size(); i += 2) {
      const MarkerObservation& m = whole.markers[i];
      const int half = static_cast<int>(std::ceil(std::sqrt(m.area_px))) + 4;  // beyond the blob's edge
      windows.emplace_back(static_cast<int>(m.pixel.x()) - half, static_cast<int>(m.pixel.y()) - half, 2 * half + 1,
                           2 * half + 1);
      chosen.push_back(&m);
    }
    const ViewDetections windowed = detector_.DetectInWindows(image, camera, windows);
    auto same = [](const MarkerObservation& a, const MarkerObservation& b) {
      return (a.pixel - b.pixel).norm() < 1e-9 && std::abs(a.sigma_px - b.sigma_px) < 1e-12 && a.area_px == b.area_px &&
             a.saturated == b.saturated;
    };
    for (const MarkerObservation* m : chosen) {
      bool found = false;
      for (const auto& w : windowed.markers) found = found || same(w, *m);
      EXPECT_TRUE(found) << what << ": the marker at " << m->pixel.transpose() << " of its own window";
      inside += found;
    }
    for (const auto& w : windowed.markers) {
      bool in_whole = false;
      for (const auto& m : whole.markers) in_whole = in_whole || same(w, m);
      EXPECT_TRUE(in_whole) << what << ": " << w.pixel.transpose() << " is not one of Detect's markers";
    }
    for (const auto& m : whole.markers) {
      double gap = 1e9;  // from the marker's centre to the nearest window's edge
      for (const cv::Rect& r : windows) {
        const double dx = std::max({r.x - m.pixel.x(), 0.0, m.pixel.x() - (r.x + r.width)});
        const double dy = std::max({r.y - m.pixel.y(), 0.0, m.pixel.y() - (r.y + r.height)});
        gap = std::min(gap, std::hypot(dx, dy));
      }
      if (gap < std::sqrt(m.area_px) + 2.0) continue;  // its blob may reach a window
      bool reported = false;
      for (const auto& w : windowed.markers) reported = reported || same(w, m);
      EXPECT_FALSE(reported) << what << ": " << m.pixel.transpose() << " lies outside every window";
      ++outside;
    }
    EXPECT_TRUE(detector_.DetectInWindows(image, camera, {}).markers.empty()) << what;
    ExpectSameDetections(detector_.DetectInWindows(image, camera, {cv::Rect(-5, -5, 4000, 4000)}), whole,
                         what + ": the whole image as one window");
  };
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const cv::Mat image = testing::ClutteredView(renderer, seed, 2).image;
    check(image, "clutter " + std::to_string(seed));
    cv::Mat image16;
    image.convertTo(image16, CV_16U, 257.0);
    check(image16, "clutter " + std::to_string(seed) + " 16-bit");
  }
  for (double depth : {1200.0, 2000.0})
    check(testing::RenderSpheres(renderer, testing::SphereGrid(camera, depth, 3, 7, 6), {}, 5).image,
          "grid at " + std::to_string(depth));
  EXPECT_GT(inside, 60);
  EXPECT_GT(outside, 60);
}

TEST_F(BlobDetectorTest, FlagsSaturatedMarkersAndStillCentresThem) {
  const CameraModel& camera = rig_.left;
  SensorParameters sensor;
  sensor.marker_peak_fraction = 2.0;  // overexposed: flat tops at 255
  SphereRenderer renderer(camera, sensor);
  const testing::RenderedView view =
      testing::RenderSpheres(renderer, testing::SphereGrid(camera, 1600.0, 9, 3, 3), {}, 9);
  const ViewDetections detections = detector_.Detect(view.image, camera);
  ASSERT_EQ(detections.markers.size(), view.truth.size());
  for (const auto& m : detections.markers) {
    EXPECT_TRUE(m.saturated);
    EXPECT_EQ(m.peak, 255.0);
  }
  EXPECT_LT(Rms(Errors(detections, view.truth)), 0.05);
}

TEST_F(BlobDetectorTest, SixteenBitImagesGiveTheSameCentres) {
  const CameraModel& camera = rig_.left;
  SphereRenderer renderer(camera, SensorParameters{});
  const testing::RenderedView view =
      testing::RenderSpheres(renderer, testing::SphereGrid(camera, 1600.0, 13, 4, 3), {}, 13);
  cv::Mat image16;
  view.image.convertTo(image16, CV_16U, 257.0);
  const ViewDetections d8 = detector_.Detect(view.image, camera);
  const ViewDetections d16 = detector_.Detect(image16, camera);
  ASSERT_EQ(d8.markers.size(), view.truth.size());
  ASSERT_EQ(d16.markers.size(), d8.markers.size());
  for (std::size_t i = 0; i < d8.markers.size(); ++i) {
    // The noise estimate bins 16-bit levels by 16, so the weight cut differs by a fraction of a level.
    EXPECT_LT((d8.markers[i].pixel - d16.markers[i].pixel).norm(), 5e-3);
    EXPECT_NEAR(d16.markers[i].peak, 257.0 * d8.markers[i].peak, 1e-9);
  }
  // A 12-bit sensor (CV_16UC1, values up to 4095) is as accurate.
  SensorParameters sensor12;
  sensor12.bit_depth = 12;
  SphereRenderer renderer12(camera, sensor12);
  const testing::RenderedView view12 =
      testing::RenderSpheres(renderer12, testing::SphereGrid(camera, 1600.0, 14, 4, 3), {}, 14);
  ASSERT_EQ(view12.image.type(), CV_16UC1);
  const std::vector<double> errors = Errors(detector_.Detect(view12.image, camera), view12.truth);
  for (double e : errors) ASSERT_TRUE(std::isfinite(e));
  EXPECT_LT(Rms(errors), 0.03);
}

TEST_F(BlobDetectorTest, WrongSizeOrTypeIsAnErrorNamingBoth) {
  const CameraModel& camera = rig_.left;
  try {
    detector_.Detect(cv::Mat::zeros(480, 640, CV_8UC1), camera);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("640x480"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1280x1024"), std::string::npos) << e.what();
  }
  try {
    detector_.Detect(cv::Mat::zeros(1024, 1280, CV_32FC1), camera);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("CV_32F"), std::string::npos) << e.what();
  }
  EXPECT_THROW(detector_.Detect(cv::Mat::zeros(1024, 1280, CV_8UC3), camera), std::invalid_argument);
  EXPECT_THROW(detector_.Detect(cv::Mat(), camera), std::invalid_argument);
}

TEST_F(BlobDetectorTest, DarkAndUniformImagesHaveNoMarkers) {
  const CameraModel& camera = rig_.left;
  std::mt19937 rng(1);
  const cv::Mat dark = FinishImage(cv::Mat::zeros(camera.height(), camera.width(), CV_32F), TestImageStyle{}, rng);
  EXPECT_TRUE(detector_.Detect(dark, camera).markers.empty());
  EXPECT_TRUE(detector_.Detect(cv::Mat(camera.height(), camera.width(), CV_8UC1, cv::Scalar(255)), camera)
                  .markers.empty());
}

TEST_F(BlobDetectorTest, ConcurrentCallsGiveTheSameResults) {
  const CameraModel& camera = rig_.left;
  SphereRenderer renderer(camera, SensorParameters{});
  const testing::RenderedView a = testing::RenderSpheres(renderer, testing::SphereGrid(camera, 1300.0, 21, 6, 5), {}, 21);
  const testing::RenderedView b = testing::RenderSpheres(renderer, testing::SphereGrid(camera, 1900.0, 22, 6, 5), {}, 22);
  const ViewDetections expected_a = detector_.Detect(a.image, camera);
  const ViewDetections expected_b = detector_.Detect(b.image, camera);
  ViewDetections got_a, got_b;
  std::thread t1([&] { for (int i = 0; i < 20; ++i) got_a = detector_.Detect(a.image, camera); });
  std::thread t2([&] { for (int i = 0; i < 20; ++i) got_b = detector_.Detect(b.image, camera); });
  t1.join();
  t2.join();
  ASSERT_EQ(got_a.markers.size(), expected_a.markers.size());
  ASSERT_EQ(got_b.markers.size(), expected_b.markers.size());
  for (std::size_t i = 0; i < got_a.markers.size(); ++i)
    EXPECT_EQ(got_a.markers[i].pixel, expected_a.markers[i].pixel);
  for (std::size_t i = 0; i < got_b.markers.size(); ++i)
    EXPECT_EQ(got_b.markers[i].pixel, expected_b.markers[i].pixel);
}

TEST(MarkerDetectorFactory, MakesBothDetectorsByName) {
  EXPECT_EQ(MakeMarkerDetector("default")->name(), "default");
  EXPECT_EQ(MakeMarkerDetector("paper")->name(), "paper");
  EXPECT_THROW(MakeMarkerDetector("canny"), std::invalid_argument);
  EXPECT_STREQ(ToString(RejectReason::kMerged), "merged");
  EXPECT_STREQ(ToString(RejectReason::kTouchesBorder), "touches_border");
}

}  // namespace
}  // namespace nir
