// Detection benchmark: accuracy against the true projection of each sphere centre, misses
// and false detections per 1000 markers, and time per 1280x1024 view beside SimpleBlobDetector and
// one plain pass over the pixels. Figures are Google Benchmark counters; docs/detection.md quotes
// them. Frames come from the simulator's renderer (Simulation/sphere_renderer.h) through the
// paper's rig, default sensor unless stated.
//   build/<dir>/Logic/Detection/nir_detection_benchmarks
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <random>

#include "Detection/blob_marker_detector.h"
#include "Testing/detection_timing.h"
#include "Detection/paper_marker_detector.h"
#include "Testing/rendered_views.h"
#include "Geometry/stereo_rig.h"

namespace nir {
namespace {

const StereoRig& Rig() {
  static const StereoRig rig = PaperRig();
  return rig;
}

// Detector variants compared in the accuracy runs: the default, its alternatives, the paper's.
const MarkerDetector& Variant(int index) {
  static const std::vector<std::unique_ptr<MarkerDetector>> variants = [] {
    std::vector<std::unique_ptr<MarkerDetector>> v;
    v.push_back(std::make_unique<BlobMarkerDetector>());
    BlobDetectorOptions binary;
    binary.centroid = CentroidMethod::kBinary;
    v.push_back(std::make_unique<BlobMarkerDetector>(binary));
    BlobDetectorOptions no_cut;
    no_cut.weight_cut_sigmas = 0.0;
    v.push_back(std::make_unique<BlobMarkerDetector>(no_cut));
    BlobDetectorOptions uncorrected;
    uncorrected.correct_distortion_bias = false;
    v.push_back(std::make_unique<BlobMarkerDetector>(uncorrected));
    v.push_back(std::make_unique<PaperMarkerDetector>());
    BlobDetectorOptions pixel_by_pixel;
    pixel_by_pixel.run_length_regions = false;
    v.push_back(std::make_unique<BlobMarkerDetector>(pixel_by_pixel));
    return v;
  }();
  return *variants.at(index);
}
const char* kVariantNames[] = {"default", "default_binary_centroid", "default_no_weight_cut",
                               "default_no_lens_bias_correction", "paper",
                               "default_pixel_by_pixel_regions"};

// Sensors: 0 noiseless (still quantised), 1 the simulator's default, 2 half the exposure.
SensorParameters Sensor(int kind) {
  SensorParameters sensor;
  if (kind == 0) sensor.noise = false;
  if (kind == 2) sensor.marker_peak_fraction *= 0.5;
  return sensor;
}

// One renderer per (camera, sensor): they cache the lens rays.
SphereRenderer& Renderer(int camera, int sensor) {
  static std::map<std::pair<int, int>, std::unique_ptr<SphereRenderer>> renderers;
  auto& r = renderers[{camera, sensor}];
  if (!r) r = std::make_unique<SphereRenderer>(camera == 0 ? Rig().left : Rig().right, Sensor(sensor));
  return *r;
}

std::vector<testing::RenderedView> AccuracyFrames(SphereRenderer& renderer, double depth_mm, int region) {
  std::vector<testing::RenderedView> frames;
  for (int f = 0; f < 4; ++f) {
    const unsigned seed = static_cast<unsigned>(depth_mm) * 7 + region * 3 + f;
    frames.push_back(testing::RenderSpheres(
        renderer, testing::RegionSpheres(renderer.camera(), depth_mm, region, seed), {}, seed));
  }
  return frames;
}

// args: variant, camera (0 left, 1 right), depth mm, region (0 centre, 1 corners), sensor (Sensor()).
void BM_Accuracy(benchmark::State& state) {
  const MarkerDetector& detector = Variant(static_cast<int>(state.range(0)));
  const CameraModel& camera = state.range(1) == 0 ? Rig().left : Rig().right;
  const auto frames = AccuracyFrames(Renderer(static_cast<int>(state.range(1)), static_cast<int>(state.range(4))),
                                     static_cast<double>(state.range(2)), static_cast<int>(state.range(3)));
  std::vector<double> errors;
  int missed = 0, markers = 0;
  for (auto _ : state) {
    errors.clear();
    missed = markers = 0;
    for (const testing::RenderedView& frame : frames) {
      const ViewDetections detections = detector.Detect(frame.image, camera);
      for (const auto& t : frame.truth) {
        ++markers;
        double best = 1e9;
        for (const auto& m : detections.markers) best = std::min(best, (m.pixel - t).norm());
        if (best < 1.5) {
          errors.push_back(best);
        } else {
          ++missed;
        }
      }
    }
  }
  double sum = 0.0;
  for (double e : errors) sum += e * e;
  std::sort(errors.begin(), errors.end());
  const char* sensors[] = {" noiseless", "", " half exposure"};
  state.SetLabel(std::string(kVariantNames[state.range(0)]) + (state.range(1) == 0 ? " left" : " right") +
                 (state.range(3) == 0 ? " centre" : " corners") + sensors[state.range(4)]);
  state.counters["rms_px"] = errors.empty() ? -1.0 : std::sqrt(sum / errors.size());
  state.counters["p99_px"] =
      errors.empty() ? -1.0 : errors[std::min(errors.size() - 1, static_cast<std::size_t>(0.99 * errors.size()))];
  state.counters["markers"] = markers;
  state.counters["missed"] = missed;
}
BENCHMARK(BM_Accuracy)
    ->ArgsProduct({{0, 4}, {0, 1}, {1200, 1600, 2000}, {0, 1}, {1}})
    ->ArgsProduct({{1, 2, 3}, {0, 1}, {1200, 2000}, {1}, {1}})
    ->ArgsProduct({{0, 1, 2, 3, 4}, {1}, {1200}, {1}, {0}})
    ->ArgsProduct({{0, 4}, {0}, {1600}, {0}, {0, 2}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// Misses and false detections per 1000 whole markers over 50 cluttered views of the left camera
// (22 markers, 3 glints, 2 pairs of overlapping spheres each). args: variant. A detection counts as
// found within 1 px of a whole or front sphere, or 4 of its sigmas of a partly hidden one; any other
// is false.
void BM_Robustness(benchmark::State& state) {
  const MarkerDetector& detector = Variant(static_cast<int>(state.range(0)));
  const CameraModel& camera = Rig().left;
  std::vector<testing::RenderedView> frames;
  for (int i = 0; i < 50; ++i) frames.push_back(testing::ClutteredView(Renderer(0, 1), 100 + i, 2));
  int markers = 0, missed = 0, false_detections = 0, hidden_accepted = 0, overlapping = 0, overlapping_found = 0;
  int hidden = 0, hidden_found = 0;
  for (auto _ : state) {
    markers = missed = false_detections = hidden_accepted = overlapping = overlapping_found = 0;
    hidden = hidden_found = 0;
    for (const auto& frame : frames) {
      const ViewDetections detections = detector.Detect(frame.image, camera);
      auto near = [&](const std::vector<Eigen::Vector2d>& points, const Eigen::Vector2d& p, double radius) {
        for (const auto& q : points)
          if ((p - q).norm() < radius) return true;
        return false;
      };
      for (const auto& t : frame.truth) {
        ++markers;
        bool found = false;
        for (const auto& m : detections.markers) found = found || (m.pixel - t).norm() < 1.0;
        missed += !found;
      }
      for (const auto& t : frame.overlapping) {
        ++overlapping;
        for (const auto& m : detections.markers) overlapping_found += (m.pixel - t).norm() < 1.0;
      }
      hidden += static_cast<int>(frame.hidden.size());
      for (const auto& m : detections.markers) {
        if (near(frame.truth, m.pixel, 1.0) || near(frame.overlapping, m.pixel, 1.0)) continue;
        // A partly hidden sphere split out of its merged blob, at its true centre: a detection, not a
        // false one.
        if (near(frame.hidden, m.pixel, 4.0 * m.sigma_px)) {
          ++hidden_found;
          continue;
        }
        ++false_detections;
        hidden_accepted += near(frame.hidden, m.pixel, 12.0);
      }
    }
  }
  state.SetLabel(kVariantNames[state.range(0)]);
  state.counters["markers"] = markers;
  state.counters["missed_per_1000"] = 1000.0 * missed / markers;
  state.counters["false_per_1000"] = 1000.0 * false_detections / markers;
  state.counters["false_at_hidden_per_1000"] = 1000.0 * hidden_accepted / markers;
  state.counters["overlapping_front_found"] = overlapping_found;
  state.counters["overlapping_front"] = overlapping;
  state.counters["partly_hidden"] = hidden;
  state.counters["partly_hidden_found"] = hidden_found;
}
BENCHMARK(BM_Robustness)->Arg(0)->Arg(4)->Iterations(1)->Unit(benchmark::kMillisecond);

const testing::RenderedView& TimingView() {
  static const testing::RenderedView frame = testing::ClutteredView(Renderer(0, 1), 7);
  return frame;
}

void BM_DetectView(benchmark::State& state) {
  const MarkerDetector& detector = Variant(static_cast<int>(state.range(0)));
  const testing::RenderedView& frame = TimingView();
  for (auto _ : state) benchmark::DoNotOptimize(detector.Detect(frame.image, Rig().left));
  state.SetLabel(kVariantNames[state.range(0)]);
}
BENCHMARK(BM_DetectView)->Arg(0)->Arg(5)->Arg(4)->Unit(benchmark::kMillisecond);

// A new image every call, as from a camera: 24 different cluttered views (50 MB with the pixel pass
// below, beyond the caches), so neither the image nor the branch history is warm. The pixel pass
// over the same sequence is the memory-bound floor.
const std::vector<testing::RenderedView>& FreshViews() {
  static const std::vector<testing::RenderedView> views = [] {
    std::vector<testing::RenderedView> v;
    for (unsigned seed = 0; seed < 24; ++seed) v.push_back(testing::ClutteredView(Renderer(0, 1), 300 + seed, 2));
    return v;
  }();
  return views;
}
void BM_DetectFreshView(benchmark::State& state) {
  const MarkerDetector& detector = Variant(static_cast<int>(state.range(0)));
  const auto& views = FreshViews();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(detector.Detect(views[i++ % views.size()].image, Rig().left));
  state.SetLabel(kVariantNames[state.range(0)]);
}
BENCHMARK(BM_DetectFreshView)->Arg(0)->Arg(5)->Unit(benchmark::kMillisecond);
void BM_PixelPassFreshView(benchmark::State& state) {
  const auto& views = FreshViews();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(PixelPass(views[i++ % views.size()].image));
}
BENCHMARK(BM_PixelPassFreshView)->Unit(benchmark::kMillisecond);

void BM_SimpleBlobDetectorView(benchmark::State& state) {
  const testing::RenderedView& frame = TimingView();
  for (auto _ : state) benchmark::DoNotOptimize(RunSimpleBlobDetector(frame.image));
}
BENCHMARK(BM_SimpleBlobDetectorView)->Unit(benchmark::kMillisecond);

void BM_PixelPassView(benchmark::State& state) {
  const testing::RenderedView& frame = TimingView();
  for (auto _ : state) benchmark::DoNotOptimize(PixelPass(frame.image));
}
BENCHMARK(BM_PixelPassView)->Unit(benchmark::kMillisecond);

void BM_DetectView16Bit(benchmark::State& state) {
  const MarkerDetector& detector = Variant(static_cast<int>(state.range(0)));
  cv::Mat image16;
  TimingView().image.convertTo(image16, CV_16U, 257.0);
  for (auto _ : state) benchmark::DoNotOptimize(detector.Detect(image16, Rig().left));
  state.SetLabel(kVariantNames[state.range(0)]);
}
BENCHMARK(BM_DetectView16Bit)->Arg(0)->Arg(5)->Arg(4)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace nir
