// Replay of a sequence folder, paced by the steady clock (absolute deadlines, so pacing does not drift).
#include "Capture/sequence_source.h"

#include <cmath>
#include <thread>

#include "Sequence/sequence_messages.h"

namespace nir {

SequenceSource::SequenceSource(const std::string& folder, SequenceSourceOptions options)
    : reader_(folder), options_(options) {
  if (reader_.size() == 0) throw SourceError(NoFramesMessage(folder));
  if (!(options_.rate_hz >= 0.0) || !std::isfinite(options_.rate_hz))
    throw SourceError("replay rate must be >= 0 Hz");
}

std::optional<StereoFrame> SequenceSource::Next() {
  if (next_ >= reader_.size()) {
    if (!options_.loop) return std::nullopt;
    // Timestamps continue past the last frame by one mean frame interval.
    const StereoFrame last = reader_.Read(reader_.size() - 1);
    const double span = last.timestamp() - reader_.Read(0).timestamp();
    const double interval = reader_.size() > 1 ? span / (reader_.size() - 1)
                                               : (options_.rate_hz > 0 ? 1.0 / options_.rate_hz : 0.0);
    loop_offset_s_ += span + interval;
    next_ = 0;
  }
  if (options_.rate_hz > 0.0) {
    const auto now = std::chrono::steady_clock::now();
    if (!start_) start_ = now;
    const auto deadline = *start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                        std::chrono::duration<double>(delivered_ / options_.rate_hz));
    if (deadline > now) std::this_thread::sleep_until(deadline);
  }
  StereoFrame frame;
  try {
    frame = reader_.Read(next_);
  } catch (const SequenceError& e) {
    throw SourceError(e.what());
  }
  frame.index = delivered_;
  frame.timestamp_left += loop_offset_s_;
  frame.timestamp_right += loop_offset_s_;
  ++next_;
  ++delivered_;
  return frame;
}

std::string SequenceSource::Describe() const {
  std::string text = "sequence " + reader_.folder() + " (" + std::to_string(reader_.size()) + " frames";
  if (options_.rate_hz > 0.0) text += ", " + std::to_string(options_.rate_hz) + " Hz";
  if (options_.loop) text += ", looping";
  return text + ")";
}

}  // namespace nir
