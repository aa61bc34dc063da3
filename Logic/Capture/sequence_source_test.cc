#include "Capture/sequence_source.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>

namespace nir {
namespace {

std::string WriteSequence(const std::string& name, int frames) {
  const auto folder = std::filesystem::path(NIR_TEST_TMP_DIR) / "capture" / name;
  std::filesystem::remove_all(folder);
  SequenceWriter writer(folder.string());
  for (int i = 0; i < frames; ++i) {
    StereoFrame frame;
    frame.index = i;
    frame.timestamp_left = frame.timestamp_right = 10.0 + 0.1 * i;
    frame.left = cv::Mat(4, 6, CV_8UC1, cv::Scalar(i));
    frame.right = cv::Mat(4, 6, CV_8UC1, cv::Scalar(100 + i));
    writer.Write(frame);
  }
  return folder.string();
}

TEST(SequenceSource, ReplaysEveryFrameInOrderThenEnds) {
  SequenceSource source(WriteSequence("replay", 3));
  for (int i = 0; i < 3; ++i) {
    auto frame = source.Next();
    ASSERT_TRUE(frame.has_value());
    EXPECT_EQ(frame->index, i);
    EXPECT_EQ(frame->left.at<std::uint8_t>(0, 0), i);
    EXPECT_EQ(frame->right.at<std::uint8_t>(3, 5), 100 + i);
    EXPECT_NEAR(frame->timestamp(), 10.0 + 0.1 * i, 1e-9);
  }
  EXPECT_FALSE(source.Next().has_value());
  EXPECT_NE(source.Describe().find("3 frames"), std::string::npos);
}

TEST(SequenceSource, LoopsWithIncreasingTimestamps) {
  SequenceSource source(WriteSequence("loop", 2), {0.0, true});
  std::vector<double> times;
  for (int i = 0; i < 5; ++i) times.push_back(source.Next()->timestamp());
  for (int i = 1; i < 5; ++i) EXPECT_NEAR(times[i] - times[i - 1], 0.1, 1e-9) << i;
}

TEST(SequenceSource, PacesAtTheRequestedRate) {
  SequenceSource source(WriteSequence("paced", 4), {50.0, false});
  const auto start = std::chrono::steady_clock::now();
  while (source.Next()) {
  }
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(elapsed, 3.0 / 50.0 - 1e-3);  // frames 1..3 wait 20 ms each
}

TEST(SequenceSource, RejectsEmptyAndMissingSequences) {
  EXPECT_THROW(SequenceSource(WriteSequence("empty", 0)), SourceError);
  EXPECT_THROW(SequenceSource("/nonexistent/sequence"), SequenceError);
}

// Faults (docs/reliability.md): a truncated and a missing image in a replayed sequence are skipped
// and counted; the frames around them arrive with their own timestamps, and looping goes on.
TEST(SequenceSource, SkipsTruncatedAndMissingImagesAndKeepsLooping) {
  const std::string folder = WriteSequence("faults", 4);
  const auto left1 = std::filesystem::path(folder) / "left" / "000001.png";
  std::filesystem::resize_file(left1, std::filesystem::file_size(left1) / 2);  // truncated
  std::filesystem::remove(std::filesystem::path(folder) / "right" / "000002.png");
  std::ofstream(std::filesystem::path(folder) / "right" / "000002.png") << "not a png";  // unreadable
  SequenceSource source(folder, {0.0, true});
  std::vector<double> times;
  for (int i = 0; i < 4; ++i) times.push_back(source.Next()->timestamp());
  // Frames 0 and 3 of each pass; the loop step stays 0.1 s per frame.
  EXPECT_NEAR(times[0], 10.0, 1e-9);
  EXPECT_NEAR(times[1], 10.3, 1e-9);
  EXPECT_NEAR(times[2], 10.4, 1e-9);
  EXPECT_NEAR(times[3], 10.7, 1e-9);
  EXPECT_EQ(source.frames_skipped(), 4u);
}

// Preloaded: the same frames, pixels and timestamps as reading each pass from disk; a bad image is
// reported and counted once, at start; each delivery owns its pixels.
TEST(SequenceSource, PreloadedReplayDeliversWhatTheFilesHold) {
  const std::string folder = WriteSequence("preload", 4);
  std::ofstream(std::filesystem::path(folder) / "right" / "000002.png") << "not a png";
  SequenceSource from_disk(folder, {0.0, true});
  SequenceSourceOptions options;
  options.loop = true;
  options.preload = true;
  SequenceSource preloaded(folder, options);
  EXPECT_EQ(preloaded.frames_skipped(), 1u);
  for (int i = 0; i < 6; ++i) {
    const StereoFrame a = *from_disk.Next();
    StereoFrame b = *preloaded.Next();
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.index, b.index);
    EXPECT_DOUBLE_EQ(a.timestamp(), b.timestamp());
    EXPECT_EQ(cv::norm(a.left, b.left, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(a.right, b.right, cv::NORM_INF), 0.0);
    b.right.setTo(0);  // must not reach the next pass's copy (compared with the disk's above)
  }
  EXPECT_EQ(preloaded.frames_skipped(), 1u);
  EXPECT_NE(preloaded.Describe().find("preloaded"), std::string::npos);
}

TEST(SequenceSource, AnUnreadableSequenceIsAnErrorNotASpin) {
  const std::string folder = WriteSequence("unreadable", 2);
  for (const char* name : {"000000.png", "000001.png"})
    std::ofstream(std::filesystem::path(folder) / "left" / name) << "garbage";
  SequenceSource source(folder, {0.0, true});
  EXPECT_THROW(source.Next(), SourceError);
}

}  // namespace
}  // namespace nir
