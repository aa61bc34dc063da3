// Replay of a sequence folder, paced by the steady clock (absolute deadlines, so pacing does not drift).
#include "Capture/sequence_source.h"

#include <cmath>
#include <thread>

#include <spdlog/spdlog.h>

#include "Sequence/sequence_messages.h"

namespace nir {

SequenceSource::SequenceSource(const std::string& folder, SequenceSourceOptions options)
    : reader_(folder), options_(options) {
  if (reader_.size() == 0) throw SourceError(NoFramesMessage(folder));
  if (!(options_.rate_hz >= 0.0) || !std::isfinite(options_.rate_hz))
    throw SourceError("replay rate must be >= 0 Hz");
  if (!options_.preload) return;
  preloaded_.resize(reader_.size());
  std::size_t bytes = 0;
  bool any = false;
  for (std::size_t i = 0; i < reader_.size(); ++i) {
    try {
      StereoFrame frame = reader_.Read(i);
      bytes += frame.left.total() * frame.left.elemSize() + frame.right.total() * frame.right.elemSize();
      if (bytes > kMaxPreloadBytes)
        throw SourceError(reader_.folder() + ": too large to preload (more than " +
                          std::to_string(kMaxPreloadBytes >> 20) + " MB of images by frame " + frame.name + ")");
      preloaded_[i] = std::move(frame);
      any = true;
    } catch (const SequenceError& e) {
      ++skipped_;
      spdlog::warn("{} (frame skipped)", e.what());
    }
  }
  if (!any) throw SourceError(reader_.folder() + ": no frame of the sequence can be read");
}

// A frame that cannot be read (missing, truncated or unreadable image) is skipped with a one-line
// warning and counted, so that one bad file does not stop a replay; a pass in which no frame can be
// read is an error (otherwise a looping replay would spin on it).
std::optional<StereoFrame> SequenceSource::Next() {
  while (true) {
    if (next_ >= reader_.size()) {
      if (!options_.loop) return std::nullopt;
      if (!pass_first_) throw SourceError(reader_.folder() + ": no frame of the sequence can be read");
      // Timestamps continue past the last frame by one mean frame interval (from the frames read).
      const double interval = pass_last_->first > pass_first_->first
                                  ? (pass_last_->second - pass_first_->second) /
                                        static_cast<double>(pass_last_->first - pass_first_->first)
                                  : (options_.rate_hz > 0 ? 1.0 / options_.rate_hz : 0.0);
      loop_offset_s_ += interval * static_cast<double>(reader_.size());
      pass_first_.reset();
      pass_last_.reset();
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
    if (options_.preload) {
      if (!preloaded_[next_]) {  // unreadable: reported when preloading
        ++next_;
        continue;
      }
      frame = *preloaded_[next_];
      frame.left = frame.left.clone();  // each delivery owns its pixels, as a camera's would
      frame.right = frame.right.clone();
    } else {
      try {
        frame = reader_.Read(next_);
      } catch (const SequenceError& e) {
        ++skipped_;
        spdlog::warn("{} (frame skipped)", e.what());
        ++next_;
        continue;
      }
    }
    if (!pass_first_) pass_first_.emplace(next_, frame.timestamp());
    pass_last_.emplace(next_, frame.timestamp());
    frame.index = delivered_;
    frame.timestamp_left += loop_offset_s_;
    frame.timestamp_right += loop_offset_s_;
    ++next_;
    ++delivered_;
    return frame;
  }
}

std::string SequenceSource::Describe() const {
  std::string text = "sequence " + reader_.folder() + " (" + std::to_string(reader_.size()) + " frames";
  if (options_.rate_hz > 0.0) text += ", " + std::to_string(options_.rate_hz) + " Hz";
  if (options_.loop) text += ", looping";
  if (options_.preload) text += ", preloaded";
  return text + ")";
}

}  // namespace nir
