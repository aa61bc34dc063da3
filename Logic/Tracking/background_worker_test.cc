// BackgroundWorker: jobs run on another thread, one at a time, errors come back to the waiter.
#include "Tracking/background_worker.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace nir {
namespace {

TEST(BackgroundWorker, RunsEachJobOnItsThreadAndReportsErrors) {
  BackgroundWorker worker;
  const std::thread::id caller = std::this_thread::get_id();
  for (int i = 0; i < 100; ++i) {
    int value = 0;
    std::thread::id ran_on;
    worker.Run([&] {
      value = i * 2;
      ran_on = std::this_thread::get_id();
    });
    worker.Wait();
    EXPECT_EQ(value, i * 2);
    EXPECT_NE(ran_on, caller);
  }
  worker.Run([] { throw std::runtime_error("camera gone"); });
  EXPECT_THROW(worker.Wait(), std::runtime_error);
  // Still usable after a failed job.
  bool ran = false;
  worker.Run([&] { ran = true; });
  worker.Wait();
  EXPECT_TRUE(ran);
}

}  // namespace
}  // namespace nir
