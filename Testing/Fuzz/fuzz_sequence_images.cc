// Sequence images (docs/interfaces.md "Stereo image sequence": PNG or TIFF, 8- or 16-bit mono): the
// bytes of left/0000.<ext>. The first input byte picks the extension (bit 0: .png / .tif) and the right
// image (bit 1: the same bytes / a fixed 8x8 PNG). Images that load are handed to both marker
// detectors with a camera of their size, as `nirtrack detect` and `track` do.
#include <opencv2/imgcodecs.hpp>

#include "Detection/marker_detector.h"
#include "Sequence/sequence_folder.h"
#include "fuzz_support.h"

namespace fs = std::filesystem;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const fs::path folder = nir::fuzz::ScratchDir() / "image_sequence";
  static const auto detectors = [] {
    std::vector<std::unique_ptr<nir::MarkerDetector>> d;
    d.push_back(nir::MakeMarkerDetector("default"));
    d.push_back(nir::MakeMarkerDetector("paper"));
    return d;
  }();
  const std::string ext = (data[0] & 1) ? ".tif" : ".png";
  const bool same_right = !(data[0] & 2);
  fs::remove_all(folder);
  fs::create_directories(folder / "left");
  fs::create_directories(folder / "right");
  nir::fuzz::WriteFile(folder / "left" / ("0000" + ext), data + 1, size - 1);
  if (same_right)
    nir::fuzz::WriteFile(folder / "right" / ("0000" + ext), data + 1, size - 1);
  else
    cv::imwrite((folder / "right" / ("0000" + ext)).string(), cv::Mat(8, 8, CV_8UC1, cv::Scalar(30)));
  nir::StereoFrame frame;
  try {
    frame = nir::SequenceReader(folder.string()).Read(0);
  } catch (const nir::SequenceError&) {
    return 0;
  }
  if (frame.left.empty() || frame.left.channels() != 1) nir::fuzz::Broken("an unusable image was accepted");
  if (static_cast<double>(frame.left.cols) * frame.left.rows > 1e6) return 0;  // time per input
  Eigen::Matrix3d k;
  k << 1000, 0, frame.left.cols / 2.0, 0, 1000, frame.left.rows / 2.0, 0, 0, 1;
  const nir::CameraModel camera(k, {}, frame.left.cols, frame.left.rows);
  for (const auto& detector : detectors) {
    const nir::ViewDetections found = detector->Detect(frame.left, camera);
    (void)found;
  }
  return 0;
}
