// Frames a camera never delivered, from the ids of the frames it did. GigE Vision 1.x block ids are 16
// bits and wrap from 65535 to 1 (0 is reserved; GigE Vision specification 2.0, "block_id"), so ids
// below 2^16 are compared on that ring: a step of more than half the ring either way is a wrap forward
// or a frame from before the wrap arriving late. A step from a 16-bit id to a wider one (or back) is no
// known gap. Late and repeated frames count nothing.
#pragma once

#include <cstdint>
#include <optional>

namespace nir {

struct FrameIdStep {
  std::uint64_t missing = 0;  // ids skipped between the last frame and this one
  bool newer = false;         // this id is the newest seen (the caller keeps it as the last)
};

FrameIdStep StepFrameId(std::optional<std::uint64_t> last, std::uint64_t id);

}  // namespace nir
