// Detection benchmark (issue 4): accuracy against the true projection of each sphere centre, misses
// and false detections per 1000 markers, and time per 1280x1024 view beside SimpleBlobDetector and
// one plain pass over the pixels. Figures are Google Benchmark counters; docs/detection.md quotes
// them. Frames are exact renders of spheres through the paper's rig (test_marker_image.h).
//   build/<dir>/Logic/Detection/nir_detection_benchmarks
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <random>

#include "Detection/blob_marker_detector.h"
#include "Detection/detection_timing.h"
#include "Detection/paper_marker_detector.h"
#include "Detection/test_marker_image.h"
#include "Geometry/stereo_rig.h"

namespace nir {
namespace {

constexpr double kRadiusMm = 5.75;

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
    return v;
  }();
  return *variants.at(index);
}
const char* kVariantNames[] = {"default", "default_binary_centroid", "default_no_weight_cut",
                               "default_no_lens_bias_correction", "paper"};

struct Frame {
  cv::Mat image;
  std::vector<Eigen::Vector2d> truth;  // whole markers: projections of their centres
};

// Spheres at `depth_mm` in the centre of the frame (region 0) or near its four corners (region 1).
std::vector<Frame> AccuracyFrames(const CameraModel& camera, double depth_mm, int region, double noise) {
  std::vector<Frame> frames;
  std::mt19937 rng(static_cast<unsigned>(depth_mm) * 7 + region);
  std::uniform_real_distribution<double> offset(-1.0, 1.0);
  testing::TestImageStyle style;
  style.noise_sigma = noise;
  const double spacing = 40.0;
  for (int f = 0; f < 4; ++f) {
    cv::Mat canvas = cv::Mat::zeros(camera.height(), camera.width(), CV_32F);
    Frame frame;
    std::vector<Eigen::Vector2d> anchors;
    if (region == 0) {
      anchors.push_back({camera.camera_matrix()(0, 2), camera.camera_matrix()(1, 2)});
    } else {
      const double inset = 70.0;
      anchors = {{inset, inset}, {camera.width() - inset, inset}, {inset, camera.height() - inset},
                 {camera.width() - inset, camera.height() - inset}};
    }
    for (const auto& anchor : anchors) {
      for (int i = -1; i <= 1; ++i) {
        for (int j = -1; j <= 1; ++j) {
          if (region == 1 && (i != 0 || j != 0) && (i + j) % 2 != 0) continue;  // 5 per corner
          const Eigen::Vector2d pixel =
              anchor + Eigen::Vector2d(i * spacing + 3 * offset(rng), j * spacing + 3 * offset(rng));
          const auto behind = testing::PointBehindPixel(camera, pixel, depth_mm);
          if (!behind) continue;  // beyond the lens's fold: not part of the visible image
          const Eigen::Vector3d centre = *behind;
          if (testing::AddSphere(canvas, camera, centre, kRadiusMm, style.amplitude, style.supersampling))
            frame.truth.push_back(camera.NormalizedToPixel(centre.head<2>() / centre.z()));
        }
      }
    }
    frame.image = testing::FinishImage(canvas, style, rng);
    frames.push_back(std::move(frame));
  }
  return frames;
}

// args: variant, camera (0 left, 1 right), depth mm, region (0 centre, 1 corners), noise x10.
void BM_Accuracy(benchmark::State& state) {
  const MarkerDetector& detector = Variant(static_cast<int>(state.range(0)));
  const CameraModel& camera = state.range(1) == 0 ? Rig().left : Rig().right;
  const auto frames = AccuracyFrames(camera, static_cast<double>(state.range(2)),
                                     static_cast<int>(state.range(3)), state.range(4) / 10.0);
  std::vector<double> errors;
  int missed = 0, markers = 0;
  for (auto _ : state) {
    errors.clear();
    missed = markers = 0;
    for (const Frame& frame : frames) {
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
  state.SetLabel(std::string(kVariantNames[state.range(0)]) + (state.range(1) == 0 ? " left" : " right") +
                 (state.range(3) == 0 ? " centre" : " corners"));
  state.counters["rms_px"] = errors.empty() ? -1.0 : std::sqrt(sum / errors.size());
  state.counters["p99_px"] =
      errors.empty() ? -1.0 : errors[std::min(errors.size() - 1, static_cast<std::size_t>(0.99 * errors.size()))];
  state.counters["markers"] = markers;
  state.counters["missed"] = missed;
}
BENCHMARK(BM_Accuracy)
    ->ArgsProduct({{0, 4}, {0, 1}, {1200, 1600, 2000}, {0, 1}, {20}})
    ->ArgsProduct({{1, 2, 3}, {1}, {1200, 2000}, {1}, {20}})
    ->ArgsProduct({{0, 3}, {1}, {1200}, {1}, {0}})
    ->ArgsProduct({{0, 4}, {0}, {1600}, {0}, {0, 50}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// A view as the issue specifies for timing: 3 tools (18 markers), 4 loose spheres, 3 glints, and for
// the robustness counts 2 partially hidden spheres, at 1.2-2.0 m. Returns whole-marker truth.
Frame ClutteredView(const CameraModel& camera, unsigned seed, std::vector<Eigen::Vector2d>* hidden = nullptr) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(80.0, camera.width() - 80.0), v(80.0, camera.height() - 80.0);
  std::uniform_real_distribution<double> depth(1200.0, 2000.0), angle(0.0, M_PI);
  cv::Mat canvas = cv::Mat::zeros(camera.height(), camera.width(), CV_32F);
  Frame frame;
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
  for (int i = 0; i < 22; ++i) {  // 3 x 6 tool markers + 4 loose spheres
    const Eigen::Vector3d centre = testing::PointBehindPixel(camera, free_spot(45.0), depth(rng)).value();
    if (testing::AddSphere(canvas, camera, centre, kRadiusMm, 200.0, 2))
      frame.truth.push_back(camera.NormalizedToPixel(centre.head<2>() / centre.z()));
  }
  for (int i = 0; i < 3; ++i) testing::AddGlint(canvas, free_spot(45.0), 12.0, 2.5, angle(rng), 220.0);
  if (hidden) {
    for (int i = 0; i < 2; ++i) {
      const Eigen::Vector2d p = free_spot(45.0);
      const double a = angle(rng) * 2.0;
      const Eigen::Vector2d n(std::cos(a), std::sin(a));
      const double radius_px = camera.focal_px() * kRadiusMm / 1600.0;
      // Hide the part of the sphere beyond a line 0.2 radius from its centre (a third of its area).
      const Eigen::Vector3d occluder(n.x(), n.y(), -n.dot(p) - 0.2 * radius_px);
      testing::AddSphere(canvas, camera, testing::PointBehindPixel(camera, p, 1600.0).value(), kRadiusMm, 200.0, 2,
                         &occluder);
      hidden->push_back(p);
    }
  }
  frame.image = testing::FinishImage(canvas, testing::TestImageStyle{}, rng);
  return frame;
}

// Misses and false detections per 1000 whole markers over 50 cluttered views of the left camera.
// args: variant.
void BM_Robustness(benchmark::State& state) {
  const MarkerDetector& detector = Variant(static_cast<int>(state.range(0)));
  const CameraModel& camera = Rig().left;
  std::vector<Frame> frames;
  std::vector<std::vector<Eigen::Vector2d>> hidden(50);
  for (int i = 0; i < 50; ++i) frames.push_back(ClutteredView(camera, 100 + i, &hidden[i]));
  int markers = 0, missed = 0, false_detections = 0, hidden_accepted = 0;
  for (auto _ : state) {
    markers = missed = false_detections = hidden_accepted = 0;
    for (std::size_t f = 0; f < frames.size(); ++f) {
      const ViewDetections detections = detector.Detect(frames[f].image, camera);
      for (const auto& t : frames[f].truth) {
        ++markers;
        bool found = false;
        for (const auto& m : detections.markers) found = found || (m.pixel - t).norm() < 1.0;
        missed += !found;
      }
      for (const auto& m : detections.markers) {
        bool real = false;
        for (const auto& t : frames[f].truth) real = real || (m.pixel - t).norm() < 1.0;
        if (real) continue;
        ++false_detections;
        for (const auto& h : hidden[f]) hidden_accepted += (m.pixel - h).norm() < 8.0;
      }
    }
  }
  state.SetLabel(kVariantNames[state.range(0)]);
  state.counters["markers"] = markers;
  state.counters["missed_per_1000"] = 1000.0 * missed / markers;
  state.counters["false_per_1000"] = 1000.0 * false_detections / markers;
  state.counters["hidden_accepted_per_1000"] = 1000.0 * hidden_accepted / markers;
}
BENCHMARK(BM_Robustness)->Arg(0)->Arg(4)->Iterations(1)->Unit(benchmark::kMillisecond);

const Frame& TimingView() {
  static const Frame frame = ClutteredView(Rig().left, 7);
  return frame;
}

void BM_DetectView(benchmark::State& state) {
  const MarkerDetector& detector = Variant(static_cast<int>(state.range(0)));
  const Frame& frame = TimingView();
  for (auto _ : state) benchmark::DoNotOptimize(detector.Detect(frame.image, Rig().left));
  state.SetLabel(kVariantNames[state.range(0)]);
}
BENCHMARK(BM_DetectView)->Arg(0)->Arg(4)->Unit(benchmark::kMillisecond);

void BM_SimpleBlobDetectorView(benchmark::State& state) {
  const Frame& frame = TimingView();
  for (auto _ : state) benchmark::DoNotOptimize(RunSimpleBlobDetector(frame.image));
}
BENCHMARK(BM_SimpleBlobDetectorView)->Unit(benchmark::kMillisecond);

void BM_PixelPassView(benchmark::State& state) {
  const Frame& frame = TimingView();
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
BENCHMARK(BM_DetectView16Bit)->Arg(0)->Arg(4)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace nir
