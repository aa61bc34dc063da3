// timestamps.csv of a sequence folder (docs/interfaces.md "Stereo image sequence"): the bytes of the
// file, beside three real frames 0000, 0001, 0002. An accepted file gives finite timestamps to frames.
#include <opencv2/imgcodecs.hpp>

#include "Sequence/sequence_folder.h"
#include "fuzz_support.h"

namespace fs = std::filesystem;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fs::path folder = [] {
    const fs::path f = nir::fuzz::ScratchDir() / "timestamps_sequence";
    for (const char* side : {"left", "right"}) {
      fs::create_directories(f / side);
      for (const char* name : {"0000", "0001", "0002"})
        cv::imwrite((f / side / (std::string(name) + ".png")).string(), cv::Mat(8, 8, CV_8UC1, cv::Scalar(20)));
    }
    return f;
  }();
  nir::fuzz::WriteFile(folder / "timestamps.csv", data, size);
  try {
    nir::SequenceReader reader(folder.string());
    for (std::size_t i = 0; i < reader.size(); ++i) {
      const nir::StereoFrame frame = reader.Read(i);
      if (!std::isfinite(frame.timestamp_left) || !std::isfinite(frame.timestamp_right))
        nir::fuzz::Broken("non-finite timestamp accepted");
    }
  } catch (const nir::SequenceError&) {
  }
  return 0;
}
