// Golden-file checks for tests that guard byte-for-byte identical output (a rendered image, a written
// report): the test builds a text (hashes of images, or the file itself) and compares it with a file
// committed beside the test, recorded once from the code whose output is to be kept. With the
// environment variable NIR_WRITE_GOLDEN=1 the test writes the file instead (to record it again after an
// intended change of the output; the diff then shows what changed). For tests only: includes GoogleTest.
// Image hash: 64-bit FNV-1a (Fowler, Noll & Vo; IETF draft-eastlake-fnv) over the pixel bytes, row by row.
#pragma once

#include <gtest/gtest.h>

#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <iterator>
#include <opencv2/core.hpp>
#include <sstream>
#include <string>

namespace nir {

// "640x480 type 2 fnv1a64 0123456789abcdef": size, OpenCV type and the hash of the pixel bytes.
inline std::string ImageFingerprint(const cv::Mat& image) {
  std::uint64_t hash = 14695981039346656037ull;
  const std::size_t row_bytes = image.cols * image.elemSize();
  for (int y = 0; y < image.rows; ++y) {
    const unsigned char* row = image.ptr<unsigned char>(y);
    for (std::size_t i = 0; i < row_bytes; ++i) hash = (hash ^ row[i]) * 1099511628211ull;
  }
  char text[96];
  std::snprintf(text, sizeof text, "%dx%d type %d fnv1a64 %016" PRIx64, image.cols, image.rows, image.type(), hash);
  return text;
}

inline std::string ReadWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Expects `actual` to equal the golden file at `path` byte for byte (or writes it, see above). On a
// difference, names the first line that differs.
inline void ExpectMatchesGolden(const std::string& path, const std::string& actual) {
  const char* write = std::getenv("NIR_WRITE_GOLDEN");
  if (write && std::string(write) == "1") {
    std::ofstream out(path, std::ios::binary);
    out << actual;
    ASSERT_TRUE(out.good()) << path << ": could not write";
    std::cout << "wrote golden file " << path << "\n";
    return;
  }
  std::ifstream probe(path, std::ios::binary);
  ASSERT_TRUE(probe.good()) << path << ": golden file missing (record it with NIR_WRITE_GOLDEN=1)";
  const std::string expected = ReadWholeFile(path);
  if (expected == actual) return;
  std::istringstream e(expected), a(actual);
  std::string el, al;
  int line = 0;
  while (true) {
    ++line;
    const bool more_e = static_cast<bool>(std::getline(e, el)), more_a = static_cast<bool>(std::getline(a, al));
    if (!more_e && !more_a) break;
    if (!more_e || !more_a || el != al) {
      ADD_FAILURE() << path << ": differs from the output at line " << line << "\n  golden: "
                    << (more_e ? el : std::string("(end of file)")) << "\n  output: "
                    << (more_a ? al : std::string("(end of output)"));
      return;
    }
  }
  ADD_FAILURE() << path << ": differs from the output (line endings or the final newline)";
}

}  // namespace nir
