// The coarse pass of the detector's seed scan: the first pixel of a row above a threshold. Almost all
// of a tracker image is dark, so whole blocks of 256, then 64 pixels are tested first with a fixed-length
// maximum, a loop the compiler turns into SIMD maxima (16 or 32 pixels per instruction: the
// "vectorised reduction" of the GCC and Clang auto-vectorisers); only a block holding a bright pixel
// is searched pixel by pixel.
#pragma once

namespace nir {

// First x in [x_begin, width) with row[x] > threshold, or -1. T: std::uint8_t or std::uint16_t.
template <typename T>
int FirstAboveThreshold(const T* row, int x_begin, int width, T threshold);

}  // namespace nir
