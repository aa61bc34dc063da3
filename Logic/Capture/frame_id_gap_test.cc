// Frame id gaps against hand-counted id sequences.
#include "Capture/frame_id_gap.h"

#include <gtest/gtest.h>

#include <vector>

namespace nir {
namespace {

// Missing frames counted over a sequence of ids, as a camera's stream reports them.
std::uint64_t MissingOver(const std::vector<std::uint64_t>& ids) {
  std::optional<std::uint64_t> last;
  std::uint64_t missing = 0;
  for (std::uint64_t id : ids) {
    const FrameIdStep step = StepFrameId(last, id);
    missing += step.missing;
    if (step.newer) last = id;
  }
  return missing;
}

TEST(FrameIdGap, CountsSkippedIdsAndNothingForLateOrRepeatedFrames) {
  EXPECT_EQ(MissingOver({1, 2, 3, 4}), 0u);
  EXPECT_EQ(MissingOver({1, 2, 5, 6}), 2u);        // 3 and 4
  EXPECT_EQ(MissingOver({10, 12, 11, 13, 13}), 1u);  // 11 late, 13 repeated: only 11 was "missing" at 12
}

TEST(FrameIdGap, SixteenBitIdsWrapFrom65535ToOne) {
  EXPECT_EQ(MissingOver({65533, 65534, 65535, 1, 2}), 0u);
  EXPECT_EQ(MissingOver({65533, 65535, 2}), 2u);     // 65534 and 1
  // A frame from before the wrap arriving after it is late, not 65 533 frames lost.
  EXPECT_EQ(MissingOver({65534, 65535, 1, 2, 65535, 3}), 0u);
  EXPECT_EQ(MissingOver({3, 1, 2, 65535, 4}), 0u);
}

TEST(FrameIdGap, AWiderIdOrAnImplausibleJumpIsNoKnownGap) {
  // A 64-bit id beside 16-bit ones (an extended-id packet, a bad buffer): nothing counted.
  EXPECT_EQ(MissingOver({50, 51, 65588, 65589}), 0u);
  EXPECT_EQ(MissingOver({70000, 70003}), 2u);          // wide ids compare directly
  EXPECT_EQ(MissingOver({70000, 70000 + 500000}), 0u);  // a restart, not half a million losses
}

}  // namespace
}  // namespace nir
