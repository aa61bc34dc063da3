// Scanline seed fill against a pixel-by-pixel breadth-first flood fill written here (8-connected),
// on random images whose bright regions have every shape a run fill must handle: U shapes and
// spirals (regions that leave a row and come back to it), diagonal-only links, image edges.
#include "Detection/scanline_fill.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>
#include <utility>

namespace nir {
namespace {

// The reference: every pixel > threshold 8-connected to the seed, by breadth-first search.
template <typename T>
std::set<std::pair<int, int>> ReferenceRegion(const cv::Mat& image, int x0, int y0, T threshold) {
  std::set<std::pair<int, int>> region{{x0, y0}};
  std::deque<std::pair<int, int>> queue{{x0, y0}};
  while (!queue.empty()) {
    const auto [x, y] = queue.front();
    queue.pop_front();
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int nx = x + dx, ny = y + dy;
        if (nx < 0 || ny < 0 || nx >= image.cols || ny >= image.rows) continue;
        if (image.at<T>(ny, nx) <= threshold || region.count({nx, ny})) continue;
        region.insert({nx, ny});
        queue.push_back({nx, ny});
      }
  }
  return region;
}

// Random blobs and strokes, about a third of the pixels bright, values from 0 to 255 (times `scale`).
template <typename T>
cv::Mat RandomRegionsImage(int width, int height, unsigned seed, int scale) {
  std::mt19937 rng(seed);
  cv::Mat image(height, width, cv::DataType<T>::type, cv::Scalar(0));
  std::uniform_int_distribution<int> value(0, 255);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (rng() % 3 == 0) image.at<T>(y, x) = static_cast<T>(value(rng) * scale);
  return image;
}

template <typename T>
void ExpectSameRegionsEverywhere(const cv::Mat& image, T threshold, int min_regions = 20) {
  std::vector<std::uint8_t> visited(image.total(), 0);
  std::vector<PixelRun> runs;
  std::vector<RegionPixel> region;
  int regions = 0;
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) {
      if (image.at<T>(y, x) <= threshold || visited[y * image.cols + x]) continue;
      ASSERT_TRUE(GrowRegionByRuns<T>(image, x, y, threshold, image.total(), visited, runs, region));
      std::set<std::pair<int, int>> grown;
      for (const RegionPixel& p : region) {
        EXPECT_TRUE(grown.insert({p.x, p.y}).second) << "pixel twice: " << p.x << ", " << p.y;
        EXPECT_EQ(p.value, static_cast<float>(image.at<T>(p.y, p.x)));
      }
      ASSERT_EQ(grown, ReferenceRegion<T>(image, x, y, threshold)) << "seed " << x << ", " << y;
      ++regions;
    }
  EXPECT_GE(regions, min_regions);
  // Every bright pixel was visited exactly by the runs; clearing leaves no flag set.
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x)
      EXPECT_EQ(visited[y * image.cols + x] != 0, image.at<T>(y, x) > threshold);
  ClearVisitedRuns(runs, image.cols, visited);
  EXPECT_TRUE(runs.empty());
  EXPECT_EQ(std::count(visited.begin(), visited.end(), 0), static_cast<long>(visited.size()));
}

TEST(ScanlineFill, GrowsTheSameRegionsAsAPixelByPixelFloodFill) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const cv::Mat image = RandomRegionsImage<std::uint8_t>(37 + 11 * seed, 23 + 7 * seed, seed, 1);
    for (int threshold : {0, 60, 140}) ExpectSameRegionsEverywhere<std::uint8_t>(image, threshold);
  }
}

TEST(ScanlineFill, SixteenBitImagesToo) {
  const cv::Mat image = RandomRegionsImage<std::uint16_t>(64, 48, 9, 257);
  ExpectSameRegionsEverywhere<std::uint16_t>(image, 30000);
}

// A spiral leaves rows and comes back to them from both sides; a diagonal staircase is connected only
// through corners.
TEST(ScanlineFill, FollowsSpiralsAndDiagonalLinks) {
  cv::Mat image(40, 40, CV_8UC1, cv::Scalar(0));
  // A square spiral inwards, arms two pixels apart (one dark pixel between: not 8-connected).
  cv::Point position(2, 2);
  const cv::Point directions[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  for (int arm = 0, length = 35; length > 0; ++arm) {
    const cv::Point end = position + directions[arm % 4] * length;
    cv::line(image, position, end, 200);
    position = end;
    if (arm % 2 == 1) length -= 2;
  }
  for (int i = 0; i < 10; ++i) image.at<std::uint8_t>(30 - i, 2 + i) = 220;  // a diagonal into the spiral
  ExpectSameRegionsEverywhere<std::uint8_t>(image, 100, 1);
}

TEST(ScanlineFill, StopsCollectingAtTheLimitButMarksTheWholeRegion) {
  cv::Mat image(30, 30, CV_8UC1, cv::Scalar(0));
  image(cv::Rect(5, 5, 20, 20)).setTo(200);  // 400 pixels
  std::vector<std::uint8_t> visited(image.total(), 0);
  std::vector<PixelRun> runs;
  std::vector<RegionPixel> region;
  EXPECT_FALSE(GrowRegionByRuns<std::uint8_t>(image, 10, 10, 100, 150, visited, runs, region));
  EXPECT_EQ(region.size(), 150u);
  EXPECT_EQ(std::count(visited.begin(), visited.end(), 1), 400);
  ClearVisitedRuns(runs, image.cols, visited);
  EXPECT_TRUE(GrowRegionByRuns<std::uint8_t>(image, 24, 24, 100, 400, visited, runs, region));
  EXPECT_EQ(region.size(), 400u);
  ClearVisitedRuns(runs, image.cols, visited);
  EXPECT_TRUE(GrowRegionByRuns<std::uint8_t>(image, 2, 2, 100, 400, visited, runs, region));  // dark seed
  EXPECT_TRUE(region.empty());
  EXPECT_TRUE(runs.empty());
}

}  // namespace
}  // namespace nir
