#include "Tracking/latest_frame_buffer.h"

#include <gtest/gtest.h>

#include <thread>

namespace nir {
namespace {

TEST(LatestFrameBuffer, KeepsOnlyTheNewestAndCountsDrops) {
  LatestFrameBuffer<int> buffer;
  EXPECT_FALSE(buffer.Put(1));
  EXPECT_TRUE(buffer.Put(2));
  EXPECT_TRUE(buffer.Put(3));
  EXPECT_EQ(buffer.dropped(), 2u);
  EXPECT_EQ(buffer.Take(), 3);
  EXPECT_EQ(buffer.TakeFor(std::chrono::milliseconds(1)), std::nullopt);
  EXPECT_FALSE(buffer.Put(4));
  EXPECT_EQ(buffer.put_count(), 4u);
}

TEST(LatestFrameBuffer, CloseDrainsThenEnds) {
  LatestFrameBuffer<int> buffer;
  buffer.Put(7);
  buffer.Close();
  EXPECT_FALSE(buffer.Put(8));  // ignored
  EXPECT_EQ(buffer.Take(), 7);
  EXPECT_EQ(buffer.Take(), std::nullopt);
}

TEST(LatestFrameBuffer, TakeWakesOnPutFromAnotherThread) {
  LatestFrameBuffer<int> buffer;
  std::thread producer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    buffer.Put(42);
  });
  EXPECT_EQ(buffer.Take(), 42);
  producer.join();
  std::thread closer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    buffer.Close();
  });
  EXPECT_EQ(buffer.Take(), std::nullopt);
  closer.join();
}

}  // namespace
}  // namespace nir
