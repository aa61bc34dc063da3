// Block-maximum threshold scan (see threshold_scan.h).
#include "Detection/threshold_scan.h"

#include <algorithm>
#include <cstdint>

namespace nir {

template <typename T>
int FirstAboveThreshold(const T* row, int x_begin, int width, T threshold) {
  // Fixed trip counts: vectorised without a scalar prologue or tail. Wide blocks first (one
  // horizontal reduction per 256 pixels), then narrow ones inside the first bright one.
  constexpr int kWideBlock = 256, kBlock = 64;
  int x = std::max(x_begin, 0);
  for (; x + kWideBlock <= width; x += kWideBlock) {
    T block_max = 0;
    for (int i = 0; i < kWideBlock; ++i) block_max = std::max(block_max, row[x + i]);
    if (block_max > threshold) break;
  }
  for (; x + kBlock <= width; x += kBlock) {
    T block_max = 0;
    for (int i = 0; i < kBlock; ++i) block_max = std::max(block_max, row[x + i]);
    if (block_max > threshold) break;
  }
  for (; x < width; ++x)
    if (row[x] > threshold) return x;
  return -1;
}

template int FirstAboveThreshold<std::uint8_t>(const std::uint8_t*, int, int, std::uint8_t);
template int FirstAboveThreshold<std::uint16_t>(const std::uint16_t*, int, int, std::uint16_t);

}  // namespace nir
