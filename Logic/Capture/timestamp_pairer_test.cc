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

TEST(TimestampPairer, ByFrameIdALostFrameLeavesItsPartnerUnpaired) {
  // Software-trigger rounds 30 ms apart paired within 50 ms (a round's two images may arrive tens of
  // ms apart): left loses round 3. By time alone left 4 pairs with right 3; by frame id right 3 is
  // dropped and left 4 pairs with right 4. Right ids are offset by 100 (ids count from each
  // camera's own start).
  auto run = [](bool by_frame_id) {
    TimestampPairer pairer(0.05, 16, by_frame_id);
    std::vector<std::pair<std::uint64_t, std::uint64_t>> pairs;
    for (int i = 0; i < 6; ++i) {
      if (i != 3) pairer.PushLeft(At(0.03 * i, i));
      pairer.PushRight(At(0.03 * i + 0.002, 100 + i));
      while (auto pair = pairer.PopPair()) pairs.emplace_back(pair->first.frame_id, pair->second.frame_id);
    }
    return pairs;
  };
  const auto by_id = run(true);
  ASSERT_EQ(by_id.size(), 5u);
  for (const auto& [left, right] : by_id) EXPECT_EQ(right, left + 100);
  const auto by_time = run(false);
  bool mispaired = false;
  for (const auto& [left, right] : by_time) mispaired |= right != left + 100;
  EXPECT_TRUE(mispaired);  // the case frame ids are for
}

TEST(TimestampPairer, ByFrameIdFollowsSixteenBitIdsAcrossTheirWrap) {
  // GigE Vision 1.x block ids go 65534, 65535, 1, 2 (0 is reserved); the right camera started 4 later.
  TimestampPairer pairer(0.005, 16, true);
  const std::uint64_t left[] = {65534, 65535, 1, 2, 3};
  const std::uint64_t right[] = {65530, 65531, 65532, 65533, 65534};
  int pairs = 0;
  for (int i = 0; i < 5; ++i) {
    pairer.PushLeft(At(0.01 * i, left[i]));
    pairer.PushRight(At(0.01 * i + 0.001, right[i]));
    while (auto pair = pairer.PopPair()) {
      EXPECT_EQ(pair->second.frame_id, right[pairs]);
      ++pairs;
    }
  }
  EXPECT_EQ(pairs, 5);
  EXPECT_EQ(pairer.dropped_left() + pairer.dropped_right(), 0u);
}

TEST(TimestampPairer, ByFrameIdRelocksWhenIdsAndTimesDisagree) {
  TimestampPairer pairer(0.005, 16, true);
  pairer.PushLeft(At(0.00, 10));
  pairer.PushRight(At(0.001, 50));
  ASSERT_TRUE(pairer.PopPair());  // locks right = left + 40
  // The right camera restarted: its ids begin again at 1 while exposures stay together in time.
  pairer.PushLeft(At(0.01, 11));
  pairer.PushRight(At(0.011, 1));
  pairer.Rebase();
  auto pair = pairer.PopPair();
  ASSERT_TRUE(pair);
  EXPECT_EQ(pair->first.frame_id, 11u);
  EXPECT_EQ(pair->second.frame_id, 1u);
  pairer.PushLeft(At(0.02, 12));
  pairer.PushRight(At(0.021, 2));
  pair = pairer.PopPair();
  ASSERT_TRUE(pair);
  EXPECT_EQ(pair->second.frame_id, 2u);
}

}  // namespace
}  // namespace nir
