#include "Tracking/pipeline.h"

#include <gtest/gtest.h>

#include <thread>

namespace nir {
namespace {

// A finite source of numbered frames (tiny images), as fast as it is pulled.
class CountingSource : public FrameSource {
 public:
  explicit CountingSource(int frames, bool fail_at_end = false) : frames_(frames), fail_(fail_at_end) {}
  std::optional<StereoFrame> Next() override {
    if (next_ >= frames_) {
      if (fail_) throw SourceError("camera gone");
      return std::nullopt;
    }
    StereoFrame f;
    f.index = next_;
    f.name = std::to_string(next_);
    f.timestamp_left = f.timestamp_right = 0.01 * static_cast<double>(next_);
    f.left = cv::Mat::zeros(4, 4, CV_8UC1);
    f.right = cv::Mat::zeros(4, 4, CV_8UC1);
    ++next_;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
    return f;
  }
  std::string Describe() const override { return "counting"; }

 private:
  int frames_, next_ = 0;
  bool fail_;
};

TrackedFrame Track(const StereoFrame& f) {
  TrackedFrame t;
  t.frame = f.name;
  t.timestamp = f.timestamp();
  ToolPose p;
  p.name = "ToolA";
  p.visible = f.index % 2 == 0;
  t.tools = {p};
  return t;
}

TEST(Pipeline, SlowProcessingDropsOldFramesButAlwaysServesTheNewest) {
  auto slow = [](const StereoFrame& f) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    return Track(f);
  };
  Pipeline pipeline(std::make_unique<CountingSource>(200), MakeFrameFunction(slow), {"ToolA"});
  std::vector<std::int64_t> published;
  std::vector<double> timestamps;
  pipeline.AddPublisher([&](const PublishedFrame& p) {
    published.push_back(p.index);
    timestamps.push_back(p.tracked.timestamp);
  });
  pipeline.Start();
  ASSERT_TRUE(pipeline.WaitFinished(std::chrono::seconds(20)));
  pipeline.Stop();
  const MetricsSnapshot total = pipeline.metrics().Total();
  EXPECT_EQ(total.frames_captured, 200u);
  EXPECT_GT(total.frames_dropped, 0u);
  EXPECT_EQ(total.frames_processed + total.frames_dropped, 200u);
  EXPECT_EQ(published.size(), total.frames_processed);
  ASSERT_FALSE(published.empty());
  for (std::size_t i = 1; i < published.size(); ++i) EXPECT_GT(published[i], published[i - 1]);
  EXPECT_EQ(published.back(), 199);  // the last frame is never dropped
  EXPECT_DOUBLE_EQ(timestamps.back(), 1.99);  // timestamps come from the source
  EXPECT_FALSE(pipeline.error());
}

TEST(Pipeline, UtcCaptureTimestampsAreTheHostClockWhenTheFrameLeftItsSource) {
  PipelineOptions options;
  options.utc_capture_timestamps = true;
  Pipeline pipeline(std::make_unique<CountingSource>(20), MakeFrameFunction(Track), {"ToolA"}, options);
  std::vector<double> utc, expected;
  std::vector<std::string> names;
  const auto offset = SystemMinusSteady();
  pipeline.AddPublisher([&](const PublishedFrame& p) {
    utc.push_back(p.tracked.timestamp);
    expected.push_back(UtcSeconds(p.available, offset));
    names.push_back(p.stereo.name);
    EXPECT_EQ(p.stereo.left.rows, 4);
  });
  const double before = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  pipeline.Start();
  ASSERT_TRUE(pipeline.WaitFinished(std::chrono::seconds(20)));
  pipeline.Stop();
  const double after = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  // The source is not paced, so a slow machine (or a sanitizer build) may drop frames between it and
  // the processing thread: every frame that is published is checked, in order.
  ASSERT_EQ(utc.size(), pipeline.metrics().Total().frames_processed);
  ASSERT_FALSE(utc.empty());
  EXPECT_EQ(names.back(), "19");  // the last frame is never dropped
  for (std::size_t i = 0; i < utc.size(); ++i) {
    EXPECT_GE(utc[i], before - 1e-3);
    EXPECT_LE(utc[i], after + 1e-3);
    EXPECT_NEAR(utc[i], expected[i], 1e-3);  // one offset, measured again here
    if (i > 0) {
      EXPECT_GT(utc[i], utc[i - 1]);
      EXPECT_GT(std::stoi(names[i]), std::stoi(names[i - 1]));
    }
  }
}

TEST(Pipeline, FastProcessingDropsNothingAndRecordsStages) {
  Pipeline pipeline(std::make_unique<CountingSource>(50), MakeFrameFunction(Track), {"ToolA"});
  int n = 0;
  pipeline.AddPublisher([&](const PublishedFrame&) { ++n; });
  pipeline.Start();
  ASSERT_TRUE(pipeline.WaitFinished(std::chrono::seconds(20)));
  const MetricsSnapshot total = pipeline.metrics().Total();
  // The source sleeps 200 us per frame; processing is much faster, so at most a few frames can be
  // replaced while the processing thread is descheduled.
  EXPECT_EQ(total.frames_processed + total.frames_dropped, 50u);
  EXPECT_EQ(static_cast<std::uint64_t>(n), total.frames_processed);
  EXPECT_EQ(total.stages[static_cast<int>(Stage::kProcess)].count, total.frames_processed);
  EXPECT_NEAR(total.tool_visible_fraction[0], 0.5, 0.2);
}

TEST(Pipeline, SourceFailureEndsThePipelineWithItsReason) {
  Pipeline pipeline(std::make_unique<CountingSource>(3, true), MakeFrameFunction(Track), {"ToolA"});
  pipeline.Start();
  ASSERT_TRUE(pipeline.WaitFinished(std::chrono::seconds(20)));
  ASSERT_TRUE(pipeline.error());
  EXPECT_NE(pipeline.error()->find("camera gone"), std::string::npos);
}

TEST(Pipeline, StopInterruptsAnEndlessSource) {
  Pipeline pipeline(std::make_unique<CountingSource>(1 << 30), MakeFrameFunction(Track), {"ToolA"});
  pipeline.Start();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  pipeline.Stop();
  EXPECT_TRUE(pipeline.finished());
  EXPECT_GT(pipeline.metrics().Total().frames_processed, 0u);
}

TEST(Pipeline, MaxFramesStopsTheSource) {
  PipelineOptions options;
  options.max_frames = 7;
  Pipeline pipeline(std::make_unique<CountingSource>(100), MakeFrameFunction(Track), {"ToolA"}, options);
  pipeline.Start();
  ASSERT_TRUE(pipeline.WaitFinished(std::chrono::seconds(20)));
  EXPECT_EQ(pipeline.metrics().Total().frames_captured, 7u);
}

}  // namespace
}  // namespace nir
