// Where stereo frames come from: a recorded sequence, the simulator, or two cameras. Sources are pulled
// by the pipeline's capture thread; they own no threads of their own.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>

#include "Sequence/stereo_frame.h"

namespace nir {

class SourceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Blocks until the next frame is available (a live source paces itself at its frame rate).
  // nullopt at the end of a finite source. Throws SourceError when the source fails (camera gone).
  virtual std::optional<StereoFrame> Next() = 0;
  virtual std::string Describe() const = 0;
  // Asks a Next() that may be waiting (a live source waiting out a camera outage) to return nullopt
  // soon. Called from another thread; live sources override it.
  virtual void Interrupt() {}
};

}  // namespace nir
