// Frame id gaps: frame_id_gap.h.
#include "Capture/frame_id_gap.h"

namespace nir {

FrameIdStep StepFrameId(std::optional<std::uint64_t> last, std::uint64_t id) {
  constexpr std::int64_t kRing = 65535;  // ids 1..65535
  constexpr std::uint64_t kSixteenBits = 0xFFFF;
  // A gap larger than this (frames) is no loss the camera could have had: a restart or a bad id.
  constexpr std::int64_t kLargestGap = 100000;
  if (!last) return {0, true};
  const bool ring = id <= kSixteenBits && *last <= kSixteenBits;
  if (!ring && (id <= kSixteenBits) != (*last <= kSixteenBits)) return {0, true};
  std::int64_t step = std::int64_t(id) - std::int64_t(*last);
  if (ring && step < -kRing / 2) step += kRing;       // wrapped forward: 65535 -> 1
  else if (ring && step > kRing / 2) step -= kRing;   // from before the wrap, late
  if (step <= 0) return {0, false};
  return {step > 1 && step < kLargestGap ? std::uint64_t(step - 1) : 0, true};
}

}  // namespace nir
