// Scanline seed fill (see scanline_fill.h): Smith 1979, Heckbert 1990.
#include "Detection/scanline_fill.h"

#include <algorithm>
#include <cstring>

namespace nir {

namespace {

// A seed and the run it was found from (parent_y -1: none); that run need not be scanned again.
struct RunSeed {
  int x, y;
  int parent_y, parent_begin, parent_end;
};

thread_local std::vector<RunSeed> g_scanline_seeds;

// Pushes one seed for each run of pixels > threshold in [begin, end) of `row` not yet seen.
template <typename T>
void PushRunSeeds(const T* row, const std::uint8_t* seen, int begin, int end, T threshold, int y,
                  const PixelRun& parent, std::vector<RunSeed>& seeds) {
  for (int x = begin; x < end; ++x) {
    if (row[x] <= threshold) continue;
    if (!seen[x]) seeds.push_back({x, y, parent.y, parent.x_begin, parent.x_end});
    while (x + 1 < end && row[x + 1] > threshold) ++x;
  }
}

}  // namespace

template <typename T>
bool GrowRegionByRuns(const cv::Mat& image, int x0, int y0, T threshold, std::size_t max_pixels,
                      std::vector<std::uint8_t>& visited, std::vector<PixelRun>& visited_runs,
                      std::vector<RegionPixel>& region) {
  const int w = image.cols, h = image.rows;
  std::vector<RunSeed>& seeds = g_scanline_seeds;
  region.clear();
  seeds.clear();
  if (image.ptr<T>(y0)[x0] <= threshold) return true;  // a dark seed has no region
  seeds.push_back({x0, y0, -1, 0, 0});
  bool overflow = false;
  while (!seeds.empty()) {
    const RunSeed seed = seeds.back();
    seeds.pop_back();
    std::uint8_t* seen = visited.data() + static_cast<std::size_t>(seed.y) * w;
    // Runs are marked whole, so a seed already seen lies in a run already taken.
    if (seen[seed.x]) continue;
    const T* row = image.ptr<T>(seed.y);
    PixelRun run{seed.y, seed.x, seed.x + 1};
    while (run.x_begin > 0 && row[run.x_begin - 1] > threshold) --run.x_begin;
    while (run.x_end < w && row[run.x_end] > threshold) ++run.x_end;
    std::memset(seen + run.x_begin, 1, static_cast<std::size_t>(run.x_end - run.x_begin));
    visited_runs.push_back(run);
    const std::size_t taken = std::min<std::size_t>(run.x_end - run.x_begin, max_pixels - region.size());
    overflow = overflow || taken < static_cast<std::size_t>(run.x_end - run.x_begin);
    for (int x = run.x_begin; x < run.x_begin + static_cast<int>(taken); ++x)
      region.push_back({x, seed.y, static_cast<float>(row[x])});
    // The runs of the neighbouring rows that touch [x_begin - 1, x_end], except the parent run.
    const int scan_begin = std::max(0, run.x_begin - 1), scan_end = std::min(w, run.x_end + 1);
    for (const int ny : {seed.y - 1, seed.y + 1}) {
      if (ny < 0 || ny >= h) continue;
      const T* neighbour = image.ptr<T>(ny);
      const std::uint8_t* neighbour_seen = visited.data() + static_cast<std::size_t>(ny) * w;
      if (ny != seed.parent_y) {
        PushRunSeeds(neighbour, neighbour_seen, scan_begin, scan_end, threshold, ny, run, seeds);
        continue;
      }
      // The parent run is maximal: its neighbours on the row are dark, and it is taken.
      PushRunSeeds(neighbour, neighbour_seen, scan_begin, std::min(scan_end, seed.parent_begin), threshold, ny,
                   run, seeds);
      PushRunSeeds(neighbour, neighbour_seen, std::max(scan_begin, seed.parent_end), scan_end, threshold, ny,
                   run, seeds);
    }
  }
  return !overflow;
}

template bool GrowRegionByRuns<std::uint8_t>(const cv::Mat&, int, int, std::uint8_t, std::size_t,
                                             std::vector<std::uint8_t>&, std::vector<PixelRun>&,
                                             std::vector<RegionPixel>&);
template bool GrowRegionByRuns<std::uint16_t>(const cv::Mat&, int, int, std::uint16_t, std::size_t,
                                              std::vector<std::uint8_t>&, std::vector<PixelRun>&,
                                              std::vector<RegionPixel>&);

void ClearVisitedRuns(std::vector<PixelRun>& runs, int width, std::vector<std::uint8_t>& visited) {
  for (const PixelRun& run : runs)
    std::memset(visited.data() + static_cast<std::size_t>(run.y) * width + run.x_begin, 0,
                static_cast<std::size_t>(run.x_end - run.x_begin));
  runs.clear();
}

}  // namespace nir
