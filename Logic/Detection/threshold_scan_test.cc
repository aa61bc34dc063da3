// Block-maximum threshold scan against a plain pixel-by-pixel search, with the bright pixel at every
// position around the block borders (63/64, 255/256), at the row's ends, and rows of widths that are
// not multiples of a block.
#include "Detection/threshold_scan.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

namespace nir {
namespace {

template <typename T>
int PlainFirstAbove(const std::vector<T>& row, int x_begin, T threshold) {
  for (int x = x_begin; x < static_cast<int>(row.size()); ++x)
    if (row[x] > threshold) return x;
  return -1;
}

template <typename T>
void ExpectSameAsPlainSearch(T dark, T threshold, T bright) {
  std::mt19937 rng(5);
  for (int width : {1, 63, 64, 65, 255, 256, 257, 700, 1280}) {
    for (int bright_x = 0; bright_x < width; ++bright_x) {
      const bool near_border = bright_x % 64 <= 1 || bright_x % 64 >= 62 || bright_x >= width - 2;
      if (!near_border && rng() % 8 != 0) continue;  // every border position, some others
      std::vector<T> row(width, dark);
      row[bright_x] = bright;
      if (rng() % 2) row[(bright_x + 1 + rng() % width) % width] = threshold;  // at, not above
      for (int x_begin : {0, bright_x, bright_x + 1, std::max(0, bright_x - 64)}) {
        ASSERT_EQ(FirstAboveThreshold<T>(row.data(), x_begin, width, threshold), PlainFirstAbove(row, x_begin, threshold))
            << "width " << width << " bright at " << bright_x << " from " << x_begin;
      }
    }
  }
}

TEST(ThresholdScan, FindsTheFirstBrightPixelWhereverItIs) {
  ExpectSameAsPlainSearch<std::uint8_t>(10, 40, 41);
  ExpectSameAsPlainSearch<std::uint8_t>(0, 254, 255);
  ExpectSameAsPlainSearch<std::uint16_t>(100, 4000, 4001);
  ExpectSameAsPlainSearch<std::uint16_t>(0, 65534, 65535);
}

TEST(ThresholdScan, DarkRowsAndEmptyRangesHaveNone) {
  const std::vector<std::uint8_t> dark(1280, 40);
  EXPECT_EQ(FirstAboveThreshold<std::uint8_t>(dark.data(), 0, 1280, 40), -1);
  EXPECT_EQ(FirstAboveThreshold<std::uint8_t>(dark.data(), 1280, 1280, 0), -1);
  EXPECT_EQ(FirstAboveThreshold<std::uint8_t>(dark.data(), 5, 1280, 39), 5);
}

}  // namespace
}  // namespace nir
