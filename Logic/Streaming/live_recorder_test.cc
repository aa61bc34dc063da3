// The live recorder against the real sequence reader: what it writes is a sequence folder that
// SequenceReader reads back (images, timestamps, rig, tools) with the tracked frames beside it; names
// that would leave the recordings folder are refused; a full queue drops and counts.
#include "Streaming/live_recorder.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <thread>

#include "Sequence/sequence_folder.h"
#include "Sequence/tracking_jsonl.h"

namespace nir {
namespace {
namespace fs = std::filesystem;

fs::path FreshRoot(const std::string& name) {
  const fs::path root = fs::path(NIR_TEST_TMP_DIR) / ("live_recorder_" + name);
  fs::remove_all(root);
  fs::create_directories(root);
  return root;
}

std::vector<ToolDefinition> Tools() {
  ToolDefinition a;
  a.name = "ToolA";
  a.markers = {{0, 0, 0}, {70, 0, 0}, {0, 70, 0}, {-40, 20, 0}};
  return {a};
}

StereoFrame Stereo(int i, int size = 16) {
  StereoFrame f;
  f.name = "src" + std::to_string(i);
  f.index = i;
  f.timestamp_left = f.timestamp_right = 0.5 * i;  // the source's time: not what is recorded
  f.left = cv::Mat(size, size, CV_8UC1, cv::Scalar(i));
  f.right = cv::Mat(size, size, CV_8UC1, cv::Scalar(100 + i));
  return f;
}

TrackedFrame Tracked(double utc, bool visible) {
  TrackedFrame t;
  t.frame = "src";
  t.timestamp = utc;
  ToolPose p;
  p.name = "ToolA";
  p.visible = visible;
  p.tracker_from_tool = Eigen::Translation3d(1, 2, 1500) * Eigen::Isometry3d::Identity();
  t.tools = {p};
  return t;
}

TEST(LiveRecorder, RefusesNamesThatLeaveTheFolderOrExist) {
  const fs::path root = FreshRoot("names");
  fs::create_directories(root / "taken");
  fs::create_directories(root.parent_path() / "live_recorder_outside");
  fs::create_symlink(root.parent_path() / "live_recorder_outside", root / "link");
  LiveRecorder recorder(root.string(), PaperRig(), Tools());
  auto refusal = [&](const std::string& name) {
    try {
      recorder.ResolveFolder(name);
    } catch (const RecordingError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(refusal("../escape").find("leaves the recordings folder"), std::string::npos);
  EXPECT_NE(refusal("a/../../escape.mha").find("leaves the recordings folder"), std::string::npos);
  EXPECT_NE(refusal("/tmp/abs").find("absolute"), std::string::npos);
  EXPECT_NE(refusal("link/inside").find("leaves the recordings folder"), std::string::npos);
  EXPECT_NE(refusal("taken").find("already exists"), std::string::npos);
  EXPECT_NE(refusal("taken.igs.mha").find("already exists"), std::string::npos);
  EXPECT_NE(refusal("").find("empty"), std::string::npos);
  EXPECT_EQ(recorder.ResolveFolder("Run1.igs.mha"), fs::canonical(root).string() + "/Run1");
  EXPECT_EQ(recorder.ResolveFolder("patient/run2"), fs::canonical(root).string() + "/patient/run2");
  EXPECT_THROW(LiveRecorder((root / "missing").string(), PaperRig(), Tools()), RecordingError);
}

TEST(LiveRecorder, WritesASequenceFolderTheReaderReplays) {
  const fs::path root = FreshRoot("replay");
  LiveRecorder recorder(root.string(), PaperRig(), Tools());
  EXPECT_THROW(recorder.Stop(), RecordingError);
  const std::string folder = recorder.Start("Take.mha");
  EXPECT_THROW(recorder.Start("Other"), RecordingError);  // one at a time
  const double t0 = 1.76e9;
  for (int i = 0; i < 5; ++i) {
    recorder.Offer(Stereo(i), Tracked(t0 + 0.01 * i, i != 2));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const RecordingSummary summary = recorder.Stop();
  EXPECT_FALSE(recorder.recording());
  EXPECT_EQ(summary.folder, folder);
  EXPECT_EQ(summary.frames_written + summary.frames_dropped, 5u);
  EXPECT_EQ(summary.frames_dropped, 0u);
  EXPECT_TRUE(summary.error.empty());
  recorder.Offer(Stereo(9), Tracked(t0, true));  // not recording: ignored

  SequenceReader reader(folder);
  ASSERT_EQ(reader.size(), 5u);
  EXPECT_TRUE(reader.has_rig());
  ASSERT_TRUE(reader.has_tools());
  EXPECT_EQ(reader.LoadTools()[0].name, "ToolA");
  const std::vector<TrackedFrame> tracked = ReadTrackedFrames(folder + "/tracking.jsonl");
  ASSERT_EQ(tracked.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    const StereoFrame f = reader.Read(i);
    EXPECT_NEAR(f.timestamp(), t0 + 0.01 * static_cast<double>(i), 1e-6);  // the UTC time, not the source's
    EXPECT_EQ(f.left.at<std::uint8_t>(3, 3), i);
    EXPECT_EQ(f.right.at<std::uint8_t>(3, 3), 100 + i);
    EXPECT_EQ(tracked[i].frame, f.name);
    EXPECT_NEAR(tracked[i].timestamp, f.timestamp(), 1e-6);
    EXPECT_EQ(tracked[i].tools[0].visible, i != 2);
  }
}

TEST(LiveRecorder, AFullQueueDropsAndCountsWithoutBlocking) {
  const fs::path root = FreshRoot("drops");
  LiveRecorder recorder(root.string(), PaperRig(), Tools(), /*queue_frames=*/2);
  recorder.Start("burst");
  // 100 PNG pairs of 512x512 take far longer to write than to offer: most find the queue full. The
  // frames are made first, so that the offers come back to back even in a slow (sanitizer) build.
  std::vector<StereoFrame> stereo;
  std::vector<TrackedFrame> tracked;
  for (int i = 0; i < 100; ++i) {
    stereo.push_back(Stereo(i, 512));
    tracked.push_back(Tracked(1.76e9 + i, true));
  }
  for (int i = 0; i < 100; ++i) recorder.Offer(stereo[i], tracked[i]);
  const RecordingSummary summary = recorder.Stop();
  EXPECT_GT(summary.frames_dropped, 0u);
  EXPECT_EQ(summary.frames_written + summary.frames_dropped, 100u);
  EXPECT_EQ(SequenceReader(summary.folder).size(), summary.frames_written);
}

}  // namespace
}  // namespace nir
