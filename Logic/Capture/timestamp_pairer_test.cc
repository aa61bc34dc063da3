#include "Capture/timestamp_pairer.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

namespace nir {
namespace {

TimedImage At(double t, std::uint64_t id) { return TimedImage{t, cv::Mat(), id}; }

TEST(TimestampPairer, PairsEqualRateStreamsWithJitter) {
  TimestampPairer pairer(0.005);
  // 100 Hz, right camera 1.5 ms late (transfer time), in arrival order.
  for (int i = 0; i < 5; ++i) {
    pairer.PushLeft(At(0.01 * i, i));
    pairer.PushRight(At(0.01 * i + 0.0015, 100 + i));
  }
  for (int i = 0; i < 5; ++i) {
    auto pair = pairer.PopPair();
    ASSERT_TRUE(pair);
    EXPECT_EQ(pair->first.frame_id, std::uint64_t(i));
    EXPECT_EQ(pair->second.frame_id, std::uint64_t(100 + i));
  }
  EXPECT_FALSE(pairer.PopPair());
  EXPECT_EQ(pairer.dropped_left(), 0u);
  EXPECT_EQ(pairer.dropped_right(), 0u);
}

TEST(TimestampPairer, DropsImagesWhosePartnerWasLost) {
  TimestampPairer pairer(0.005);
  // Right frame 1 was lost on the wire; left frame 3 too.
  for (int i : {0, 1, 2, 4}) pairer.PushLeft(At(0.01 * i, i));
  for (int i : {0, 2, 3, 4}) pairer.PushRight(At(0.01 * i + 0.001, 10 + i));
  std::vector<std::pair<std::uint64_t, std::uint64_t>> pairs;
  while (auto pair = pairer.PopPair()) pairs.emplace_back(pair->first.frame_id, pair->second.frame_id);
  const std::vector<std::pair<std::uint64_t, std::uint64_t>> expected{{0, 10}, {2, 12}, {4, 14}};
  EXPECT_EQ(pairs, expected);
  EXPECT_EQ(pairer.dropped_left(), 1u);   // left 1
  EXPECT_EQ(pairer.dropped_right(), 1u);  // right 3
}

TEST(TimestampPairer, WaitsForTheOtherSide) {
  TimestampPairer pairer(0.005);
  pairer.PushLeft(At(1.0, 1));
  EXPECT_FALSE(pairer.PopPair());
  EXPECT_TRUE(pairer.left_pending());
  pairer.PushRight(At(1.004, 2));
  auto pair = pairer.PopPair();
  ASSERT_TRUE(pair);
  EXPECT_FALSE(pairer.left_pending());
  EXPECT_FALSE(pairer.right_pending());
}

TEST(TimestampPairer, BoundsTheQueueOfASilentSide) {
  TimestampPairer pairer(0.005, 3);
  for (int i = 0; i < 10; ++i) pairer.PushLeft(At(0.01 * i, i));
  EXPECT_EQ(pairer.dropped_left(), 7u);
  pairer.PushRight(At(0.09, 99));
  auto pair = pairer.PopPair();
  ASSERT_TRUE(pair);
  EXPECT_EQ(pair->first.frame_id, 9u);
}

TEST(TimestampPairer, RejectsBadSettings) {
  EXPECT_THROW(TimestampPairer(0.0), std::invalid_argument);
  EXPECT_THROW(TimestampPairer(-1.0), std::invalid_argument);
  EXPECT_THROW(TimestampPairer(0.01, 0), std::invalid_argument);
}

}  // namespace
}  // namespace nir
