// The 8-connected region of pixels above a threshold around a seed, grown run by run: each row's
// maximal run of bright pixels is found by a linear scan, marked visited as a whole, and the runs of
// the rows above and below that touch it (one pixel diagonal included) are pushed as the next seeds.
// The scanline seed fill of A. R. Smith, "Tint fill" (SIGGRAPH 1979), as described by P. Heckbert,
// "A Seed Fill Algorithm" (Graphics Gems, 1990); it visits the same pixels as a pixel-by-pixel flood
// fill, testing each one's neighbours in linear row scans instead of eight random reads per pixel.
#pragma once

#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace nir {

struct RegionPixel {
  int x, y;
  float value;
};

// Pixels [x_begin, x_end) of row y.
struct PixelRun {
  int y, x_begin, x_end;
};

// Grows the region of pixels > threshold 8-connected to (x0, y0), which must not be visited yet (a
// seed at or below the threshold gives an empty region). `visited` has one flag per pixel (row-major, image.cols wide); the region's runs are set
// in it and appended to `visited_runs` (for the caller to clear). `region` receives the pixels, at
// most max_pixels of them: the rest are still marked visited and the function returns false.
// T: std::uint8_t or std::uint16_t, the image's depth.
template <typename T>
bool GrowRegionByRuns(const cv::Mat& image, int x0, int y0, T threshold, std::size_t max_pixels,
                      std::vector<std::uint8_t>& visited, std::vector<PixelRun>& visited_runs,
                      std::vector<RegionPixel>& region);

// Clears the flags of the runs in `visited` (image.cols wide) and empties `runs`.
void ClearVisitedRuns(std::vector<PixelRun>& runs, int width, std::vector<std::uint8_t>& visited);

}  // namespace nir
