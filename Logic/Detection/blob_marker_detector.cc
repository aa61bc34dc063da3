// Default marker detector (see blob_marker_detector.h).
// - Seeding and region growing: a sparse threshold scan and 8-connected flood fill, touching only
//   the pixels of bright regions (no full-image filter).
// - Centre: background-subtracted, intensity-weighted centre of gravity ("thresholded centre of
//   gravity"; Shortis, Clarke & Short 1994, "A comparison of some techniques for the subpixel location
//   of discrete target images"), chosen over the binary centroid by the measurements in
//   docs/detection.md.
// - Lens bias: the centroid of the distorted blob is not the distorted image of the disc's centre;
//   to second order it is shifted by the lens's curvature and area change over the blob. We predict
//   that shift with the unscented transform (Julier & Uhlmann 1997) of the blob's second moments
//   through CameraModel::NormalizedToPixel and subtract it.
// - Uncertainty: propagation of independent pixel noise through the weighted centroid.
#include "Detection/blob_marker_detector.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "Detection/detector_input.h"
#include "Detection/marker_size.h"
#include "Detection/scanline_fill.h"
#include "Detection/threshold_scan.h"

namespace nir {
namespace {

// Visited flags reused across calls on the same thread; only the pixels that were set are cleared.
std::vector<std::uint8_t>& VisitedBuffer(std::size_t size) {
  thread_local std::vector<std::uint8_t> visited;
  if (visited.size() < size) visited.assign(size, 0);
  return visited;
}

template <typename T>
float Pixel(const cv::Mat& image, int x, int y) {
  return static_cast<float>(image.ptr<T>(y)[x]);
}

// Flood fill of the pixels above `threshold`, 8-connected, from (x0, y0), pixel by pixel (the
// reference for GrowRegionByRuns, which grows the same region run by run). Stops collecting beyond
// max_pixels (the rest of a huge region is still marked visited so it does not seed again).
template <typename T>
bool GrowRegion(const cv::Mat& image, int x0, int y0, T threshold, std::size_t max_pixels,
                std::vector<std::uint8_t>& visited, std::vector<int>& marked, std::vector<int>& stack,
                std::vector<RegionPixel>& region) {
  const int w = image.cols, h = image.rows;
  region.clear();
  stack.clear();
  // The stack holds x and y side by side: no division per pixel.
  stack.push_back(x0);
  stack.push_back(y0);
  visited[y0 * w + x0] = 1;
  marked.push_back(y0 * w + x0);
  bool overflow = false;
  const std::ptrdiff_t step = static_cast<std::ptrdiff_t>(image.step1());
  const T* const origin = image.ptr<T>(0);
  while (!stack.empty()) {
    const int y = stack.back();
    stack.pop_back();
    const int x = stack.back();
    stack.pop_back();
    const int index = y * w + x;
    const T* centre = origin + y * step + x;
    if (region.size() < max_pixels) {
      region.push_back({x, y, static_cast<float>(*centre)});
    } else {
      overflow = true;
    }
    if (x > 0 && y > 0 && x < w - 1 && y < h - 1) {
      // Interior: the eight neighbours without bounds checks.
      const int offsets[8] = {-w - 1, -w, -w + 1, -1, 1, w - 1, w, w + 1};
      const std::ptrdiff_t pixel_offsets[8] = {-step - 1, -step, -step + 1, -1, 1, step - 1, step, step + 1};
      const int dx[8] = {-1, 0, 1, -1, 1, -1, 0, 1};
      const int dy[8] = {-1, -1, -1, 0, 0, 1, 1, 1};
      for (int k = 0; k < 8; ++k) {
        const int n = index + offsets[k];
        if (visited[n] || centre[pixel_offsets[k]] <= threshold) continue;
        visited[n] = 1;
        marked.push_back(n);
        stack.push_back(x + dx[k]);
        stack.push_back(y + dy[k]);
      }
      continue;
    }
    for (int dy = -1; dy <= 1; ++dy) {
      const int ny = y + dy;
      if (ny < 0 || ny >= h) continue;
      const T* row = image.ptr<T>(ny);
      for (int dx = -1; dx <= 1; ++dx) {
        const int nx = x + dx;
        if (nx < 0 || nx >= w) continue;
        const int n = ny * w + nx;
        if (visited[n] || row[nx] <= threshold) continue;
        visited[n] = 1;
        marked.push_back(n);
        stack.push_back(nx);
        stack.push_back(ny);
      }
    }
  }
  return !overflow;
}

// First x >= x_begin in the row with a value above threshold, or -1. Tests blocks of 32 pixels
// with a maximum first (the reference for FirstAboveThreshold).
template <typename T>
int NextAbove(const T* row, int x_begin, int width, T threshold) {
  constexpr int kBlock = 32;
  int x = x_begin;
  while (x < width) {
    const int end = std::min(width, x + kBlock);
    T block_max = 0;
    for (int i = x; i < end; ++i) block_max = std::max(block_max, row[i]);
    if (block_max > threshold) {
      for (int i = x; i < end; ++i)
        if (row[i] > threshold) return i;
    }
    x = end;
  }
  return -1;
}

struct Moments {
  double n = 0.0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
};

// A blob of two overlapping sphere images (kMerged), and what SplitMergedBlob needs of it.
struct MergedBlob {
  Eigen::Vector2d centre;          // of the pixels above half maximum
  Eigen::Matrix2d to_undistorted;  // pixel offsets -> locally undistorted, round-marker units
  Eigen::Vector2d major;           // long axis, undistorted units
  double waist = 0.0;              // where the discs meet, along major from centre
  double half = 0.0;               // half-maximum level
  double peak = 0.0;
  bool saturated = false;
};

// Circle through points by least squares: Kasa's algebraic fit (I. Kasa, IEEE Trans. Instrum. Meas.
// 25(1), 1976) refined by Gauss-Newton on the geometric distances (Chernov, "Circular and Linear
// Regression", CRC 2010, ch. 4). Returns false when degenerate.
bool FitCircle(const std::vector<Eigen::Vector2d>& points, Eigen::Vector2d* centre, double* radius,
               double* rms) {
  const int n = static_cast<int>(points.size());
  if (n < 5) return false;
  Eigen::MatrixXd a(n, 3);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    a.row(i) << points[i].x(), points[i].y(), 1.0;
    b(i) = -points[i].squaredNorm();
  }
  const Eigen::Vector3d abc = a.colPivHouseholderQr().solve(b);
  Eigen::Vector2d c(-0.5 * abc(0), -0.5 * abc(1));
  double r_sq = c.squaredNorm() - abc(2);
  if (!(r_sq > 0.0)) return false;
  double r = std::sqrt(r_sq);
  for (int iteration = 0; iteration < 5; ++iteration) {
    Eigen::Matrix3d jtj = Eigen::Matrix3d::Zero();
    Eigen::Vector3d jtr = Eigen::Vector3d::Zero();
    for (const Eigen::Vector2d& p : points) {
      const Eigen::Vector2d d = p - c;
      const double distance = d.norm();
      if (distance < 1e-9) return false;
      const Eigen::Vector3d j(-d.x() / distance, -d.y() / distance, -1.0);
      const double residual = distance - r;
      jtj += j * j.transpose();
      jtr += j * residual;
    }
    const Eigen::Vector3d step = jtj.ldlt().solve(-jtr);
    if (!step.allFinite()) return false;
    c += step.head<2>();
    r += step(2);
    if (step.norm() < 1e-6) break;
  }
  double sum_sq = 0.0;
  for (const Eigen::Vector2d& p : points) sum_sq += std::pow((p - c).norm() - r, 2);
  *centre = c;
  *radius = r;
  *rms = std::sqrt(sum_sq / n);
  return r > 0.0 && c.allFinite();
}

// Largest angular gap between the points seen from `centre`, radians.
double LargestAngularGap(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector2d& centre) {
  std::vector<double> angles;
  for (const auto& p : points) angles.push_back(std::atan2(p.y() - centre.y(), p.x() - centre.x()));
  std::sort(angles.begin(), angles.end());
  double gap = 2.0 * M_PI - (angles.back() - angles.front());
  for (std::size_t i = 1; i < angles.size(); ++i) gap = std::max(gap, angles[i] - angles[i - 1]);
  return gap;
}

// The markers of a merged blob, each from a circle fitted to its own side's half-maximum edge (sub-pixel
// crossings between a pixel above half maximum and a 4-neighbour below it), leaving out the edge near
// the waist where the two images meet. A side is kept only when its edge is a clean arc of more than a
// half circle of a marker's size; its centre uncertainty is the fit's (larger than a whole marker's).
template <typename T>
std::vector<MarkerObservation> SplitMergedBlob(const cv::Mat& image, const std::vector<RegionPixel>& region,
                                               const MergedBlob& blob, const MarkerSizeRange& size,
                                               const BlobDetectorOptions& options) {
  std::vector<Eigen::Vector2d> sides[2];
  const int offsets[4][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
  for (const RegionPixel& p : region) {
    if (p.value < blob.half) continue;
    for (const auto& o : offsets) {
      const int qx = p.x + o[0], qy = p.y + o[1];
      if (qx < 0 || qy < 0 || qx >= image.cols || qy >= image.rows) continue;
      const double q = Pixel<T>(image, qx, qy);
      if (q >= blob.half) continue;
      const double t = (p.value - blob.half) / (p.value - q);  // linear crossing of the half level
      const Eigen::Vector2d crossing(p.x + t * o[0], p.y + t * o[1]);
      const Eigen::Vector2d u = blob.to_undistorted * (crossing - blob.centre);
      const double along = u.dot(blob.major) - blob.waist;
      if (std::abs(along) < options.split_waist_exclusion_px) continue;
      sides[along < 0.0 ? 0 : 1].push_back(u);
    }
  }
  std::vector<MarkerObservation> markers;
  const Eigen::Matrix2d to_pixels = blob.to_undistorted.inverse();
  for (const auto& points : sides) {
    Eigen::Vector2d centre;
    double radius = 0.0, rms = 0.0;
    if (points.size() < 12 || !FitCircle(points, &centre, &radius, &rms)) continue;
    if (2.0 * radius < size.min_diameter_px || 2.0 * radius > size.max_diameter_px) continue;
    if (rms > options.split_max_rms_px) continue;
    if (LargestAngularGap(points, centre) > M_PI) continue;  // less than half a circle: too weak
    MarkerObservation marker;
    marker.pixel = blob.centre + to_pixels * centre;
    marker.area_px = M_PI * radius * radius;
    marker.circularity = 1.0 - rms / radius;
    marker.peak = blob.peak;
    marker.saturated = blob.saturated;
    // Centre of a circle fitted to n points over a partial arc: about 2 rms sqrt(2 / n), with a floor
    // well above a whole marker's centroid uncertainty.
    marker.sigma_px = std::max(options.split_sigma_floor_px, 2.0 * rms * std::sqrt(2.0 / points.size()));
    markers.push_back(marker);
  }
  return markers;
}

// A stretch of one scanned row to search: [begin, end) in x.
struct ScanSpan {
  int y = 0, begin = 0, end = 0;
};

// Every step-th row from step / 2, whole (windows == nullptr) or only where the windows cover it
// (overlapping windows merged, so no pixel is scanned twice); rows top to bottom, left to right.
std::vector<ScanSpan> ScannedSpans(int w, int h, int step, const std::vector<cv::Rect>* windows) {
  std::vector<ScanSpan> spans;
  if (!windows) {
    for (int y = step / 2; y < h; y += step) spans.push_back({y, 0, w});
    return spans;
  }
  std::vector<cv::Rect> clipped;
  for (const cv::Rect& window : *windows) {
    const cv::Rect r = window & cv::Rect(0, 0, w, h);
    if (r.area() > 0) clipped.push_back(r);
  }
  // A sweep down the rows: windows enter in order of their top row and leave below their bottom one,
  // so a row looks only at the few windows crossing it, and rows between windows are skipped.
  std::sort(clipped.begin(), clipped.end(), [](const cv::Rect& a, const cv::Rect& b) { return a.y < b.y; });
  std::vector<cv::Rect> active;
  std::vector<std::pair<int, int>> row;
  std::size_t next = 0;
  const int first_row = step / 2;
  for (int y = first_row; y < h; y += step) {
    while (next < clipped.size() && clipped[next].y <= y) active.push_back(clipped[next++]);
    active.erase(std::remove_if(active.begin(), active.end(), [y](const cv::Rect& r) { return y >= r.y + r.height; }),
                 active.end());
    if (active.empty()) {
      if (next == clipped.size()) break;
      // The scanned row before the next window's first one (the loop steps onto it).
      const int k = (clipped[next].y - first_row + step - 1) / step;
      y = std::max(y, first_row + (k - 1) * step);
      continue;
    }
    row.clear();
    for (const cv::Rect& r : active) row.emplace_back(r.x, r.x + r.width);
    std::sort(row.begin(), row.end());
    const std::size_t first = spans.size();
    for (const auto& [begin, end] : row)
      if (spans.size() > first && begin <= spans.back().end) spans.back().end = std::max(spans.back().end, end);
      else spans.push_back({y, begin, end});
  }
  return spans;
}

// Rows of the background sample: scanned rows (a multiple of `step` apart, so a whole image's scan
// finds them cached) spaced for about kBackgroundSamples samples of every 8th pixel, whatever the
// image's size. Far more than a median and a MAD need, and a fixed cost per frame: a window-only
// frame of a 5-megapixel view pays no more for its levels than a 1-megapixel one.
int BackgroundRowStep(int w, int h, int step) {
  constexpr int kBackgroundSamples = 4096;
  const int per_row = std::max(1, (w + 3) / 8);
  const int rows = std::max(1, (kBackgroundSamples + per_row - 1) / per_row);
  return std::max(step, h / rows / step * step);
}

// Full scale: 255 for 8 bits; for 16-bit containers the smallest 2^b - 1 above the brightest scanned
// pixel, so 10- and 12-bit sensors get their own contrast floor and saturation level.
template <typename T>
double FullScale(const cv::Mat& image, const std::vector<ScanSpan>& spans) {
  double full_scale = MaxGreyLevel(image);
  if (image.depth() == CV_16U) {
    T brightest = 0;
    for (const ScanSpan& span : spans) {
      const T* row = image.ptr<T>(span.y);
      for (int x = span.begin; x < span.end; ++x) brightest = std::max(brightest, row[x]);
    }
    double bits_full = 255.0;
    while (bits_full < brightest && bits_full < 65535.0) bits_full = 2.0 * bits_full + 1.0;
    full_scale = bits_full;
  }
  return full_scale;
}

// What every region of one image is judged against.
struct FrameLevels {
  double full_scale = 255.0;
  BackgroundEstimate background;
  double threshold = 0.0;  // detection threshold, grey levels
  double noise = 0.5;      // background noise, at least the quantisation floor
  MarkerSizeRange size;
};

// A grown region's bounding box and peak.
struct RegionExtent {
  int x_min = 0, x_max = -1, y_min = 0, y_max = -1;
  float peak = 0.0f;
  cv::Rect box;
  Eigen::Vector2d box_centre;
};

RegionExtent ExtentOf(const std::vector<RegionPixel>& region, int w, int h) {
  RegionExtent e;
  e.x_min = w;
  e.y_min = h;
  for (const RegionPixel& p : region) {
    e.x_min = std::min(e.x_min, p.x);
    e.x_max = std::max(e.x_max, p.x);
    e.y_min = std::min(e.y_min, p.y);
    e.y_max = std::max(e.y_max, p.y);
    e.peak = std::max(e.peak, p.value);
  }
  e.box = cv::Rect(e.x_min, e.y_min, e.x_max - e.x_min + 1, e.y_max - e.y_min + 1);
  e.box_centre = Eigen::Vector2d(0.5 * (e.x_min + e.x_max), 0.5 * (e.y_min + e.y_max));
  return e;
}

// Local background: mean of the ring `margin` pixels outside the box, excluding other bright pixels
// (above `threshold`); `fallback` when the whole ring is bright.
template <typename T>
double LocalBackground(const cv::Mat& image, const RegionExtent& e, int margin, double threshold,
                       double fallback) {
  double ring_sum = 0.0;
  int ring_count = 0;
  auto add_ring = [&](int rx, int ry) {
    const double v = Pixel<T>(image, rx, ry);
    if (v <= threshold) {
      ring_sum += v;
      ++ring_count;
    }
  };
  for (int rx = e.x_min - margin; rx <= e.x_max + margin; ++rx) {
    add_ring(rx, e.y_min - margin);
    add_ring(rx, e.y_max + margin);
  }
  for (int ry = e.y_min - margin + 1; ry < e.y_max + margin; ++ry) {
    add_ring(e.x_min - margin, ry);
    add_ring(e.x_max + margin, ry);
  }
  return ring_count > 0 ? ring_sum / ring_count : fallback;
}

// Shape from the pixels above half maximum: independent of brightness and exposure. False when no
// pixel reaches `half`.
bool HalfMaximumMoments(const std::vector<RegionPixel>& region, double half, const Eigen::Vector2d& reference,
                        Moments* shape) {
  double sn = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0;  // scalars: no memory chain
  const double x_ref = reference.x(), y_ref = reference.y();  // keeps the sums small
  for (const RegionPixel& p : region) {
    // Without a branch: whether a pixel of a blob's rim is above half maximum is a coin toss to the
    // branch predictor. Adding zeros leaves the sums exactly as skipping would.
    const double in = p.value < half ? 0.0 : 1.0;
    const double dx = in * (p.x - x_ref), dy = in * (p.y - y_ref);
    sn += in;
    sx += dx;
    sy += dy;
    sxx += dx * dx;
    syy += dy * dy;
    sxy += dx * dy;
  }
  if (sn < 1.0) return false;
  shape->n = sn;
  shape->mean = Eigen::Vector2d(sx, sy) / sn;
  shape->cov << sxx / shape->n - shape->mean.x() * shape->mean.x(), sxy / shape->n - shape->mean.x() * shape->mean.y(),
      sxy / shape->n - shape->mean.x() * shape->mean.y(), syy / shape->n - shape->mean.y() * shape->mean.y();
  shape->mean += Eigen::Vector2d(x_ref, y_ref);
  shape->cov += Eigen::Matrix2d::Identity() / 12.0;  // each pixel is a unit square, not a point
  return true;
}

// The half-maximum shape in undistorted pixel units, where a round marker is round.
struct UndistortedShape {
  Eigen::Matrix2d to_undistorted;  // pixel offsets -> locally undistorted, round-marker units
  Eigen::Vector2d major;           // long axis, undistorted units
  double lambda_min = 0.0, lambda_max = 0.0;
  double axis_ratio = 0.0;
  double diameter = 0.0;  // of the disc with the shape's undistorted area
};

// Shape is judged in undistorted pixel units: the lens maps a round marker to an ellipse (the paper's
// right lens squeezes the corners radially by 20 %). `to_undistorted` is the inverse of the local lens
// Jacobian, scaled to pixels. Empty when the centre lies outside the lens's domain.
std::optional<UndistortedShape> UndistortShape(const CameraModel& camera, const Moments& shape) {
  const auto shape_normalized = camera.PixelToNormalized(shape.mean);
  if (!shape_normalized) return std::nullopt;
  UndistortedShape u;
  const Eigen::Matrix2d pixel_from_normalized =
      camera.camera_matrix().topLeftCorner<2, 2>() * camera.DistortJacobian(*shape_normalized);
  Eigen::Matrix2d to_undistorted = camera.focal_px() * pixel_from_normalized.inverse();
  // A sphere off the axis images as an ellipse stretched radially by 1 / cos(field angle) (the
  // cone's section by the image plane); compress that direction back so true markers are round.
  const double field_radius = shape_normalized->norm();
  if (field_radius > 1e-9) {
    const Eigen::Vector2d radial = *shape_normalized / field_radius;
    const double cos_field = 1.0 / std::sqrt(1.0 + field_radius * field_radius);
    to_undistorted = (Eigen::Matrix2d::Identity() - (1.0 - cos_field) * radial * radial.transpose()) *
                     to_undistorted;
  }
  const Eigen::Matrix2d cov_undistorted = to_undistorted * shape.cov * to_undistorted.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(cov_undistorted);
  u.lambda_min = std::max(eigen.eigenvalues()(0), 1e-12);
  u.lambda_max = std::max(eigen.eigenvalues()(1), 1e-12);
  u.axis_ratio = std::sqrt(u.lambda_min / u.lambda_max);
  u.diameter = 2.0 * std::sqrt(shape.n * std::abs(to_undistorted.determinant()) / M_PI);
  u.major = eigen.eigenvectors().col(1);
  u.to_undistorted = to_undistorted;
  return u;
}

// Boundary radii: pixels above half maximum with a 4-neighbour below it. radial_rmse is the normalised
// RMSE of their undistorted distances from the centre (the paper's circularity); max_radius their
// largest distance in pixels.
struct BoundaryRadii {
  double radial_rmse = 1.0;
  double max_radius = 0.0;
};

template <typename T>
BoundaryRadii MeasureBoundary(const cv::Mat& image, const std::vector<RegionPixel>& region, double half,
                              const Eigen::Vector2d& centre, const Eigen::Matrix2d& to_undistorted) {
  double radius_sum = 0.0, radius_sq_sum = 0.0, max_radius_sq = 0.0;
  int boundary = 0;
  const T* const origin = image.ptr<T>(0);
  const std::ptrdiff_t step = static_cast<std::ptrdiff_t>(image.step1());
  for (const RegionPixel& p : region) {
    if (p.value < half) continue;
    const T* pixel = origin + p.y * step + p.x;
    const bool edge = pixel[-1] < half || pixel[1] < half || pixel[-step] < half || pixel[step] < half;
    if (!edge) continue;
    const Eigen::Vector2d offset = Eigen::Vector2d(p.x, p.y) - centre;
    const double r = (to_undistorted * offset).norm();
    radius_sum += r;
    radius_sq_sum += r * r;
    max_radius_sq = std::max(max_radius_sq, offset.squaredNorm());  // one square root, at the end
    ++boundary;
  }
  const double max_radius = std::sqrt(max_radius_sq);
  BoundaryRadii b;
  const double mean_radius = boundary > 0 ? radius_sum / boundary : 0.0;
  b.radial_rmse =
      mean_radius > 0.0
          ? std::sqrt(std::max(0.0, radius_sq_sum / boundary - mean_radius * mean_radius)) / mean_radius
          : 1.0;
  b.max_radius = max_radius;
  return b;
}

// A blob that is not round: two touching discs (merged) when it is narrow in the middle of the major
// axis and as wide as one marker; then `waist` is where the discs meet, along the major axis from the
// centre (the narrowest central bin of the width profile).
struct WaistTest {
  bool merged = false;
  double waist = 0.0;
};

WaistTest TestWaist(const std::vector<RegionPixel>& region, double half, const Moments& shape,
                    const UndistortedShape& u, const MarkerSizeRange& size, const BlobDetectorOptions& options) {
  const double half_length = 2.0 * std::sqrt(u.lambda_max) + 1.0;
  const int bins = static_cast<int>(std::ceil(2.0 * half_length)) + 1;
  std::vector<int> width(bins, 0);
  for (const RegionPixel& p : region) {
    if (p.value < half) continue;
    const double t = (u.to_undistorted * (Eigen::Vector2d(p.x, p.y) - shape.mean)).dot(u.major) + half_length;
    const int bin = std::clamp(static_cast<int>(std::floor(t)), 0, bins - 1);
    ++width[bin];
  }
  const int centre_bin = static_cast<int>(std::floor(half_length));
  const int third = std::max(1, bins / 6);
  int central_min = width[centre_bin], outer_max = 0;
  for (int b = std::max(0, centre_bin - third / 2); b <= std::min(bins - 1, centre_bin + third / 2); ++b)
    central_min = std::min(central_min, width[b]);
  for (int b = 0; b < bins; ++b)
    if (std::abs(b - centre_bin) > third / 2) outer_max = std::max(outer_max, width[b]);
  const double minor_diameter = 4.0 * std::sqrt(u.lambda_min);
  const bool waisted = central_min < options.merged_waist_ratio * outer_max;
  const bool marker_wide = minor_diameter >= size.min_diameter_px && minor_diameter <= size.max_diameter_px;
  WaistTest test;
  test.merged = waisted && marker_wide;
  if (test.merged) {
    int waist_bin = centre_bin;
    for (int b = std::max(0, centre_bin - third / 2); b <= std::min(bins - 1, centre_bin + third / 2); ++b)
      if (width[b] < width[waist_bin]) waist_bin = b;
    test.waist = waist_bin + 0.5 - half_length;
  }
  return test;
}

// The sub-pixel centre of a round blob and its uncertainty.
struct SubPixelCentre {
  Eigen::Vector2d centre;
  Eigen::Matrix2d spread;  // second moments of the weights, for the lens correction
  double sigma2 = 0.0;     // centre variance, px^2
};

// Background-subtracted, intensity-weighted centroid over a disc around the half-maximum centre, with
// the propagation of independent pixel noise through it. Empty when no pixel carries weight.
// The weighted pixels are those above the cut (an integer level); their counts and grey-level moments
// about the window's corner are summed exactly in integers (a loop without branches), and the
// weighted moments about the shape centre follow from them algebraically:
// sum (I - cut) (u - c)^k = sum I (u - c)^k - cut sum (u - c)^k, expanded in powers of u.
template <typename T>
std::optional<SubPixelCentre> WeightedCentroid(const cv::Mat& image, const Eigen::Vector2d& shape_centre,
                                               double max_radius, double local_background, double noise,
                                               double full_scale, const BlobDetectorOptions& options) {
  const int w = image.cols, h = image.rows;
  const double disc_radius = max_radius + 0.5 + options.window_margin_px;
  // Never below the background: the variance model counts shot noise above it only.
  const double cut = std::max(local_background, local_background + options.weight_cut_sigmas * noise);
  const int wx0 = std::max(0, static_cast<int>(std::floor(shape_centre.x() - disc_radius)));
  const int wx1 = std::min(w - 1, static_cast<int>(std::ceil(shape_centre.x() + disc_radius)));
  const int wy0 = std::max(0, static_cast<int>(std::floor(shape_centre.y() - disc_radius)));
  const int wy1 = std::min(h - 1, static_cast<int>(std::ceil(shape_centre.y() + disc_radius)));
  const int first_weighted = std::max(0, static_cast<int>(std::floor(cut)) + 1);  // I > cut
  // Over the weighted pixels, with u = x - wx0, t = y - wy0: counts n_* and grey-level sums i_*.
  std::int64_t n = 0, n_u = 0, n_t = 0, n_uu = 0, n_tt = 0, n_ut = 0;
  std::int64_t i_1 = 0, i_u = 0, i_t = 0, i_uu = 0, i_tt = 0, i_ut = 0;
  for (int yy = wy0; yy <= wy1; ++yy) {
    const T* wrow = image.ptr<T>(yy);
    const double dy = yy - shape_centre.y();
    // The row's pixels inside the disc, an interval: found from the circle, then settled by the
    // per-pixel test, so that the loop below needs none.
    auto inside = [&](int xx) {
      const double dx = xx - shape_centre.x();
      return !(dx * dx + dy * dy > disc_radius * disc_radius);
    };
    const double half_chord = std::sqrt(std::max(0.0, disc_radius * disc_radius - dy * dy));
    int x_first = std::max(wx0, static_cast<int>(std::ceil(shape_centre.x() - half_chord)));
    int x_last = std::min(wx1, static_cast<int>(std::floor(shape_centre.x() + half_chord)));
    while (x_first <= x_last && !inside(x_first)) ++x_first;
    while (x_first > wx0 && inside(x_first - 1)) --x_first;
    while (x_last >= x_first && !inside(x_last)) --x_last;
    while (x_last < wx1 && inside(x_last + 1)) ++x_last;
    std::int64_t row_n = 0, row_nu = 0, row_nuu = 0, row_i = 0, row_iu = 0, row_iuu = 0;
    for (int xx = x_first; xx <= x_last; ++xx) {
      const std::int64_t u = xx - wx0;
      const std::int64_t weighted = wrow[xx] >= first_weighted;
      const std::int64_t value = weighted * wrow[xx];
      row_n += weighted;
      row_nu += weighted * u;
      row_nuu += weighted * u * u;
      row_i += value;
      row_iu += value * u;
      row_iuu += value * u * u;
    }
    const std::int64_t t = yy - wy0;
    n += row_n;
    n_u += row_nu;
    n_uu += row_nuu;
    n_t += row_n * t;
    n_tt += row_n * t * t;
    n_ut += row_nu * t;
    i_1 += row_i;
    i_u += row_iu;
    i_uu += row_iuu;
    i_t += row_i * t;
    i_tt += row_i * t * t;
    i_ut += row_iu * t;
  }
  // Moments about the shape centre (cu, ct in window coordinates) of the counts and of the levels.
  const double cu = shape_centre.x() - wx0, ct = shape_centre.y() - wy0;
  struct CentralSums {
    double s1, su, st, suu, stt, sut;
  };
  auto central = [&](double s1, double su, double st, double suu, double stt, double sut) {
    return CentralSums{s1,
                       su - cu * s1,
                       st - ct * s1,
                       suu - 2.0 * cu * su + cu * cu * s1,
                       stt - 2.0 * ct * st + ct * ct * s1,
                       sut - cu * st - ct * su + cu * ct * s1};
  };
  const CentralSums count = central(n, n_u, n_t, n_uu, n_tt, n_ut);
  const CentralSums level = central(i_1, i_u, i_t, i_uu, i_tt, i_ut);
  // Weights I - cut; per-pixel variances noise^2 + shot (I - background) = a + shot I.
  const double shot = options.shot_noise_dn2_per_dn * full_scale / 255.0;
  const double a = noise * noise - shot * local_background;
  const double sw = level.s1 - cut * count.s1, swx = level.su - cut * count.su, swy = level.st - cut * count.st;
  const double swxx = level.suu - cut * count.suu, swyy = level.stt - cut * count.stt;
  const double swxy = level.sut - cut * count.sut;
  const double sv = a * count.s1 + shot * level.s1, svx = a * count.su + shot * level.su;
  const double svy = a * count.st + shot * level.st, svxx = a * count.suu + shot * level.suu;
  const double svyy = a * count.stt + shot * level.stt;
  if (sw <= 0.0) return std::nullopt;
  SubPixelCentre result;
  const double mx = swx / sw, my = swy / sw;
  result.centre = shape_centre + Eigen::Vector2d(mx, my);
  result.spread << swxx / sw - mx * mx, swxy / sw - mx * my, swxy / sw - mx * my, swyy / sw - my * my;
  result.spread += Eigen::Matrix2d::Identity() / 12.0;
  // var(centre_x) = sum v_i (x_i - cx)^2 / (sum w)^2 over the weighted pixels, plus the model
  // floor; the mean of both axes is reported.
  const double sum_sq_x = svxx - 2.0 * mx * svx + sv * mx * mx;
  const double sum_sq_y = svyy - 2.0 * my * svy + sv * my * my;
  result.sigma2 = 0.5 * (sum_sq_x + sum_sq_y) / (sw * sw) + options.sigma_floor_px * options.sigma_floor_px;
  return result;
}

// The lens's second-order bias of a blob's centroid: the unscented transform of the blob's spread (in
// normalized coordinates) through the lens and K, each sigma point weighted by the local area
// magnification of the lens, minus the image of the centre. Empty when the spread is degenerate.
std::optional<Eigen::Vector2d> LensBias(const CameraModel& camera, const Eigen::Vector2d& normalized,
                                        const Eigen::Matrix2d& spread) {
  const Eigen::Matrix2d k_linear = camera.camera_matrix().topLeftCorner<2, 2>();
  const Eigen::Matrix2d pixel_from_normalized = k_linear * camera.DistortJacobian(normalized);
  const Eigen::Matrix2d inverse = pixel_from_normalized.inverse();
  const Eigen::Matrix2d spread_normalized = inverse * spread * inverse.transpose();
  Eigen::LLT<Eigen::Matrix2d> llt(spread_normalized);
  if (llt.info() != Eigen::Success) return std::nullopt;
  const Eigen::Matrix2d root = llt.matrixL();
  const Eigen::Vector2d image_of_centre = camera.NormalizedToPixel(normalized);
  Eigen::Vector2d predicted = Eigen::Vector2d::Zero();
  double weight_sum = 0.0;
  for (int axis = 0; axis < 2; ++axis) {
    for (double sign : {-1.0, 1.0}) {
      const Eigen::Vector2d point = normalized + sign * std::sqrt(2.0) * root.col(axis);
      const double area = std::abs(camera.DistortJacobian(point).determinant());
      predicted += area * camera.NormalizedToPixel(point);
      weight_sum += area;
    }
  }
  predicted /= weight_sum;
  return Eigen::Vector2d(predicted - image_of_centre);
}

// One grown region: rejected (with its reason) or turned into markers, appended to `result`.
// `complete`: the region was grown whole (not cut off at the pixel limit).
template <typename T>
void AnalyseRegion(const cv::Mat& image, const CameraModel& camera, const BlobDetectorOptions& options,
                   const FrameLevels& levels, const std::vector<RegionPixel>& region, bool complete,
                   ViewDetections* result) {
  const int w = image.cols, h = image.rows;
  const MarkerSizeRange& size = levels.size;
  auto reject = [&](const cv::Rect& box, const Eigen::Vector2d& pixel, RejectReason reason) {
    RejectedRegion r;
    r.bounding_box = box;
    r.pixel = pixel;
    r.reason = reason;
    result->rejected.push_back(r);
  };
  const RegionExtent extent = ExtentOf(region, w, h);
  const cv::Rect& box = extent.box;
  if (!complete) {
    reject(box, extent.box_centre, RejectReason::kTooLarge);
    return;
  }
  const int margin = static_cast<int>(std::ceil(options.window_margin_px)) + 1;
  if (extent.x_min - margin < 0 || extent.y_min - margin < 0 || extent.x_max + margin >= w ||
      extent.y_max + margin >= h) {
    reject(box, extent.box_centre, RejectReason::kTouchesBorder);
    return;
  }
  const double local_background =
      LocalBackground<T>(image, extent, margin, levels.threshold, levels.background.level);
  const float peak = extent.peak;
  const double half = local_background + 0.5 * (peak - local_background);
  Moments shape;
  if (!HalfMaximumMoments(region, half, extent.box_centre, &shape)) {
    reject(box, extent.box_centre, RejectReason::kOther);
    return;
  }
  const std::optional<UndistortedShape> undistorted = UndistortShape(camera, shape);
  if (!undistorted) {
    reject(box, shape.mean, RejectReason::kNotInLensDomain);
    return;
  }
  const BoundaryRadii boundary = MeasureBoundary<T>(image, region, half, shape.mean, undistorted->to_undistorted);
  const Eigen::Vector2d shape_centre = shape.mean;

  // Specks far below the smallest marker have no meaningful shape; anything larger is judged by
  // shape first, so that a thin glint is reported as not round rather than as too small.
  if (undistorted->diameter < 0.7 * size.min_diameter_px) {
    reject(box, shape_centre, RejectReason::kTooSmall);
    return;
  }
  const bool round = undistorted->axis_ratio >= options.min_axis_ratio && boundary.radial_rmse <= options.max_radial_rmse;
  if (!round) {
    const WaistTest waist = TestWaist(region, half, shape, *undistorted, size, options);
    reject(box, shape_centre, waist.merged ? RejectReason::kMerged : RejectReason::kNotRound);
    if (waist.merged && options.split_merged) {
      MergedBlob blob;
      blob.centre = shape.mean;
      blob.to_undistorted = undistorted->to_undistorted;
      blob.major = undistorted->major;
      blob.waist = waist.waist;
      blob.half = half;
      blob.peak = peak;
      blob.saturated = peak >= options.saturation_fraction * levels.full_scale;
      for (MarkerObservation& m : SplitMergedBlob<T>(image, region, blob, size, options))
        if (const auto normalized = camera.PixelToNormalized(m.pixel)) {
          m.normalized = *normalized;
          result->markers.push_back(m);
        }
    }
    return;
  }
  if (undistorted->diameter < size.min_diameter_px) {
    reject(box, shape_centre, RejectReason::kTooSmall);
    return;
  }
  if (undistorted->diameter > size.max_diameter_px) {
    reject(box, shape_centre, RejectReason::kTooLarge);
    return;
  }

  // Sub-pixel centre.
  MarkerObservation marker;
  marker.area_px = shape.n;
  marker.circularity = undistorted->axis_ratio;
  marker.peak = peak;
  marker.saturated = peak >= options.saturation_fraction * levels.full_scale;
  Eigen::Vector2d centre = shape_centre;
  Eigen::Matrix2d spread = shape.cov;  // second moments of the weights, for the lens correction
  double sigma2 = 0.0;
  if (options.centroid == CentroidMethod::kWeighted) {
    const std::optional<SubPixelCentre> weighted = WeightedCentroid<T>(
        image, shape_centre, boundary.max_radius, local_background, levels.noise, levels.full_scale, options);
    if (!weighted) {
      reject(box, shape_centre, RejectReason::kOther);
      return;
    }
    centre = weighted->centre;
    spread = weighted->spread;
    sigma2 = weighted->sigma2;
  } else {
    sigma2 = (1.0 / 12.0) / shape.n;  // quantisation of a binary centroid
  }
  marker.sigma_px = std::sqrt(std::max(sigma2, 0.0));

  std::optional<Eigen::Vector2d> normalized = camera.PixelToNormalized(centre);
  if (normalized && options.correct_distortion_bias) {
    if (const std::optional<Eigen::Vector2d> bias = LensBias(camera, *normalized, spread)) {
      centre -= *bias;
      normalized = camera.PixelToNormalized(centre);
    }
  }
  if (!normalized) {
    reject(box, centre, RejectReason::kNotInLensDomain);
    return;
  }
  marker.pixel = centre;
  marker.normalized = *normalized;
  result->markers.push_back(marker);
}

// A region is seeded on the first scanned row that crosses it, at most `step` rows below its top; its
// analysis then reads the rows below, which a fresh camera frame holds in memory, not in cache. Asking
// for the whole box a marker can cover at once lets those reads overlap instead of waiting one by one.
template <typename T>
void PrefetchMarkerBox(const cv::Mat& image, int x, int y, int step, int reach) {
  const int x0 = std::max(0, x - reach), x1 = std::min(image.cols - 1, x + 2 * reach);
  const int y0 = std::max(0, y - step - reach / 4), y1 = std::min(image.rows - 1, y + reach);
  for (int row = y0; row <= y1; ++row) {
    const char* begin = reinterpret_cast<const char*>(image.ptr<T>(row) + x0);
    const char* end = reinterpret_cast<const char*>(image.ptr<T>(row) + x1);
    for (const char* line = begin; line <= end; line += 64) __builtin_prefetch(line);
    __builtin_prefetch(end);
  }
}

// Seeding and region growing over the scanned rows (the whole image, or the windows' stretches of it);
// each region is then analysed alone (AnalyseRegion).
template <typename T>
ViewDetections DetectTyped(const cv::Mat& image, const CameraModel& camera, const BlobDetectorOptions& options,
                           const std::vector<cv::Rect>* windows = nullptr) {
  ViewDetections result;
  const int w = image.cols, h = image.rows;
  const int step = std::max(1, options.seed_row_step);
  const std::vector<ScanSpan> spans = ScannedSpans(w, h, step, windows);
  FrameLevels levels;
  levels.full_scale = FullScale<T>(image, spans);
  levels.background = EstimateBackground(image, step / 2, BackgroundRowStep(w, h, step));
  const double contrast = std::max(options.threshold_sigmas * levels.background.noise,
                                   options.min_contrast_fraction * levels.full_scale);
  levels.threshold = levels.background.level + contrast;
  if (levels.threshold >= levels.full_scale) return result;  // nothing can stand out of a saturated frame
  const T scan_threshold = static_cast<T>(std::floor(levels.threshold));

  levels.size = ExpectedMarkerDiameterPx(camera, options.sphere_diameter_mm, options.near_mm, options.far_mm,
                                         options.size_tolerance);
  // Regions larger than a few merged markers are not analysed pixel by pixel.
  const std::size_t max_pixels =
      static_cast<std::size_t>(4.0 * M_PI / 4.0 * std::pow(levels.size.max_diameter_px + 4.0, 2));

  // How far a marker seeded here can reach, with the ring and centroid margins around it.
  const int reach = static_cast<int>(std::ceil(levels.size.max_diameter_px + options.window_margin_px)) + 3;
  std::vector<std::uint8_t>& visited = VisitedBuffer(static_cast<std::size_t>(w) * h);
  std::vector<int> marked, stack;
  std::vector<PixelRun> runs;
  std::vector<RegionPixel> region;
  marked.reserve(8192);
  stack.reserve(1024);
  region.reserve(1024);
  levels.noise = std::max(levels.background.noise, 0.5);  // quantisation floor for noiseless images

  for (std::size_t s = 0; s < spans.size(); ++s) {
    const auto [y, begin, end] = spans[s];
    const T* row = image.ptr<T>(y);
    // Scanned rows are `step` rows apart, too far for the hardware prefetcher to follow: a fresh
    // camera frame would be read at memory latency at the start of every row. Ask for the stretch
    // kPrefetchSpans ahead now (kPrefetchSpans rows ahead in a whole image).
    constexpr std::size_t kPrefetchSpans = 3;
    if (s + kPrefetchSpans < spans.size()) {
      const ScanSpan& next = spans[s + kPrefetchSpans];
      const char* ahead = reinterpret_cast<const char*>(image.ptr<T>(next.y));
      for (std::size_t offset = next.begin * sizeof(T); offset < next.end * sizeof(T); offset += 64)
        __builtin_prefetch(ahead + offset);
    }
    if (!options.run_length_regions) {
      for (int x = NextAbove<T>(row, begin, end, scan_threshold); x >= 0; x = NextAbove<T>(row, x + 1, end, scan_threshold)) {
        if (visited[y * w + x]) continue;
        const bool complete = GrowRegion<T>(image, x, y, scan_threshold, max_pixels, visited, marked, stack, region);
        AnalyseRegion<T>(image, camera, options, levels, region, complete, &result);
      }
      continue;
    }
    for (int x = FirstAboveThreshold<T>(row, begin, end, scan_threshold); x >= 0;
         x = FirstAboveThreshold<T>(row, x + 1, end, scan_threshold)) {
      if (!visited[y * w + x]) {
        PrefetchMarkerBox<T>(image, x, y, step, reach);
        const bool complete = GrowRegionByRuns<T>(image, x, y, scan_threshold, max_pixels, visited, runs, region);
        AnalyseRegion<T>(image, camera, options, levels, region, complete, &result);
      }
      // The rest of this run belongs to the same region: visited now.
      while (x + 1 < end && row[x + 1] > scan_threshold) ++x;
    }
  }
  for (int index : marked) visited[index] = 0;
  ClearVisitedRuns(runs, w, visited);
  return result;
}

}  // namespace

BackgroundEstimate EstimateBackground(const cv::Mat& image, int first_row, int row_step) {
  // Median and median absolute deviation from a histogram of every 8th pixel of every row_step-th
  // row (10 000 samples for 1280 x 1024 and the default 16; the detector spaces its rows for about
  // 4 000). 16-bit levels are binned by 16 (1/16 of an 8-bit level).
  const bool sixteen = image.depth() == CV_16U;
  const int shift = sixteen ? 4 : 0;
  const int bins = sixteen ? 4096 : 256;
  // Four interleaved histograms, summed after: most samples fall in the same few bins, and one
  // histogram would make each increment wait for the previous one's store.
  std::vector<int> partial(4 * bins, 0);
  int count = 0;
  const int rows_apart = std::max(row_step, 1);
  for (int y = std::max(first_row, 0); y < image.rows; y += rows_apart) {
    // Sampled rows are far apart: a fresh camera frame is read at memory latency unless the next row is
    // asked for while this one is binned.
    if (y + rows_apart < image.rows) {
      const char* next = reinterpret_cast<const char*>(image.ptr(y + rows_apart));
      for (std::size_t offset = 0; offset < image.cols * image.elemSize(); offset += 64) __builtin_prefetch(next + offset);
    }
    int lane = 0;
    const std::uint8_t* row8 = image.ptr<std::uint8_t>(y);
    const std::uint16_t* row16 = image.ptr<std::uint16_t>(y);
    for (int x = 4; x < image.cols; x += 8, lane = (lane + 1) & 3) {
      const int v = sixteen ? row16[x] : row8[x];
      ++partial[lane * bins + (v >> shift)];
      ++count;
    }
  }
  std::vector<int> histogram(bins, 0);
  for (int b = 0; b < bins; ++b)
    histogram[b] = partial[b] + partial[bins + b] + partial[2 * bins + b] + partial[3 * bins + b];
  BackgroundEstimate estimate;
  if (count == 0) return estimate;
  const double bin_width = static_cast<double>(1 << shift);
  auto quantile_bin = [&](const std::vector<int>& h, int rank) {
    int cumulative = 0;
    for (int b = 0; b < static_cast<int>(h.size()); ++b) {
      cumulative += h[b];
      if (cumulative > rank) return b;
    }
    return static_cast<int>(h.size()) - 1;
  };
  const int median_bin = quantile_bin(histogram, count / 2);
  estimate.level = median_bin * bin_width + 0.5 * (bin_width - 1.0);  // bin centre
  // Histogram of |v - median| in bins, then its median.
  std::vector<int> deviations(bins, 0);
  for (int b = 0; b < bins; ++b) deviations[std::abs(b - median_bin)] += histogram[b];
  const int mad_bin = quantile_bin(deviations, count / 2);
  estimate.noise = 1.4826 * mad_bin * bin_width;  // MAD of a Gaussian
  return estimate;
}

BlobMarkerDetector::BlobMarkerDetector(BlobDetectorOptions options) : options_(options) {}

ViewDetections BlobMarkerDetector::Detect(const cv::Mat& image, const CameraModel& camera) const {
  CheckDetectorInput(image, camera);
  if (image.depth() == CV_16U) return DetectTyped<std::uint16_t>(image, camera, options_);
  return DetectTyped<std::uint8_t>(image, camera, options_);
}

ViewDetections BlobMarkerDetector::DetectInWindows(const cv::Mat& image, const CameraModel& camera,
                                                   const std::vector<cv::Rect>& windows) const {
  CheckDetectorInput(image, camera);
  if (image.depth() == CV_16U) return DetectTyped<std::uint16_t>(image, camera, options_, &windows);
  return DetectTyped<std::uint8_t>(image, camera, options_, &windows);
}

}  // namespace nir
