// A FrameSource replaying a recorded sequence folder (Sequence/sequence_folder.h), optionally paced at a
// frame rate (as a live camera would deliver it) and optionally looping.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "Capture/frame_source.h"
#include "Sequence/sequence_folder.h"

namespace nir {

struct SequenceSourceOptions {
  double rate_hz = 0.0;  // 0: as fast as the consumer pulls; > 0: one frame every 1/rate_hz seconds
  bool loop = false;     // start again after the last frame (timestamps keep increasing)
  // Decode every frame once when the source opens and replay from memory, so that a looping replay can
  // be paced at camera rates (PNG decoding alone limits a 1280x1024 pair to about 50 Hz here). A frame
  // that cannot be read is reported and counted once, at start. At most kMaxPreloadBytes of images.
  bool preload = false;
};
inline constexpr std::size_t kMaxPreloadBytes = std::size_t{2} << 30;

class SequenceSource : public FrameSource {
 public:
  // Throws SequenceError if the folder is not a valid sequence; SourceError if it has no frames.
  explicit SequenceSource(const std::string& folder, SequenceSourceOptions options = {});

  std::optional<StereoFrame> Next() override;
  std::string Describe() const override;
  const SequenceReader& reader() const { return reader_; }
  std::size_t frames_skipped() const { return skipped_; }  // frames that could not be read

 private:
  SequenceReader reader_;
  SequenceSourceOptions options_;
  std::size_t next_ = 0;
  std::int64_t delivered_ = 0;
  double loop_offset_s_ = 0.0;   // added to timestamps on each pass after the first
  std::size_t skipped_ = 0;
  // (index, timestamp) of the first and last frame read in this pass: the loop's time step.
  std::optional<std::pair<std::size_t, double>> pass_first_, pass_last_;
  std::optional<std::chrono::steady_clock::time_point> start_;
  std::vector<std::optional<StereoFrame>> preloaded_;  // by frame; empty where unreadable (preload)
};

}  // namespace nir
