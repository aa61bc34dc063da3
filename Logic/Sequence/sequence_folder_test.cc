#include "Sequence/sequence_folder.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "Sequence/tracking_jsonl.h"

namespace nir {
namespace {
namespace fs = std::filesystem;

std::string FreshFolder(const std::string& name) {
  const fs::path path = fs::path(NIR_TEST_TMP_DIR) / "sequence" / name;
  fs::remove_all(path);
  fs::create_directories(path.parent_path());
  return path.string();
}

cv::Mat Pattern(int type, int seed) {
  cv::Mat image(48, 64, type);
  cv::RNG rng(seed);
  rng.fill(image, cv::RNG::UNIFORM, 0, type == CV_8UC1 ? 256 : 65536);
  return image;
}

void ExpectSameImage(const cv::Mat& a, const cv::Mat& b) {
  ASSERT_EQ(a.type(), b.type());
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

TEST(SequenceFolder, RoundTripsEightAndSixteenBitFramesWithTimestamps) {
  for (int type : {CV_8UC1, CV_16UC1}) {
    const std::string folder = FreshFolder(type == CV_8UC1 ? "rt8" : "rt16");
    std::vector<StereoFrame> written;
    {
      SequenceWriter writer(folder);
      for (int i = 0; i < 3; ++i) {
        StereoFrame frame;
        frame.index = i;  // name left empty: 6-digit index
        frame.timestamp_left = 0.1 * i + 0.0001;
        frame.timestamp_right = 0.1 * i + 0.0002;
        frame.left = Pattern(type, 2 * i);
        frame.right = Pattern(type, 2 * i + 1);
        writer.Write(frame);
        written.push_back(frame);
      }
    }
    SequenceReader reader(folder);
    ASSERT_EQ(reader.size(), 3u);
    EXPECT_EQ(reader.frame_names(), (std::vector<std::string>{"000000", "000001", "000002"}));
    for (std::size_t i = 0; i < 3; ++i) {
      const StereoFrame frame = reader.Read(i);
      EXPECT_EQ(frame.name, reader.frame_names()[i]);
      EXPECT_EQ(frame.index, static_cast<std::int64_t>(i));
      ExpectSameImage(frame.left, written[i].left);
      ExpectSameImage(frame.right, written[i].right);
      EXPECT_NEAR(frame.timestamp_left, written[i].timestamp_left, 1e-9);
      EXPECT_NEAR(frame.timestamp_right, written[i].timestamp_right, 1e-9);
    }
    EXPECT_FALSE(reader.has_rig());
    EXPECT_FALSE(reader.has_truth());
    EXPECT_THROW(reader.Read(3), SequenceError);
  }
}

TEST(SequenceFolder, PairsByNameInLexicographicOrderWithoutTimestamps) {
  const std::string folder = FreshFolder("pairing");
  fs::create_directories(fs::path(folder) / "left");
  fs::create_directories(fs::path(folder) / "right");
  for (const char* name : {"b", "a", "c"}) {
    cv::imwrite((fs::path(folder) / "left" / (std::string(name) + ".png")).string(), Pattern(CV_8UC1, 1));
    cv::imwrite((fs::path(folder) / "right" / (std::string(name) + ".tiff")).string(),
                Pattern(CV_8UC1, 2));
  }
  WriteText(fs::path(folder) / "left" / "notes.txt", "ignored");
  SequenceReader reader(folder);
  EXPECT_EQ(reader.frame_names(), (std::vector<std::string>{"a", "b", "c"}));
  const StereoFrame frame = reader.Read(1);
  EXPECT_EQ(frame.timestamp_left, 0.0);
  ExpectSameImage(frame.right, Pattern(CV_8UC1, 2));
}

TEST(SequenceFolder, RejectsMissingPartnerNamingTheFile) {
  const std::string folder = FreshFolder("partner");
  {
    SequenceWriter writer(folder);
    StereoFrame frame;
    frame.name = "0001";
    frame.left = frame.right = Pattern(CV_8UC1, 0);
    writer.Write(frame);
  }
  cv::imwrite((fs::path(folder) / "left" / "0002.png").string(), Pattern(CV_8UC1, 3));
  try {
    SequenceReader reader(folder);
    FAIL() << "expected SequenceError";
  } catch (const SequenceError& e) {
    EXPECT_NE(std::string(e.what()).find("0002.png"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("partner"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SequenceReader(FreshFolder("does-not-exist")), SequenceError);
}

TEST(SequenceFolder, RejectsBadTimestampLineWithLineNumber) {
  const std::string folder = FreshFolder("badcsv");
  {
    SequenceWriter writer(folder);
    for (const char* name : {"0001", "0002"}) {
      StereoFrame frame;
      frame.name = name;
      frame.left = frame.right = Pattern(CV_8UC1, 0);
      writer.Write(frame);
    }
  }
  const fs::path csv = fs::path(folder) / "timestamps.csv";
  WriteText(csv, "name,left_timestamp_s,right_timestamp_s\n0001,0.1,0.1\n0002,abc,0.2\n");
  try {
    SequenceReader reader(folder);
    FAIL() << "expected SequenceError";
  } catch (const SequenceError& e) {
    EXPECT_NE(std::string(e.what()).find("timestamps.csv:3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("left_timestamp_s"), std::string::npos) << e.what();
  }
  WriteText(csv, "0001,0.1\n");
  EXPECT_THROW(SequenceReader{folder}, SequenceError);
  WriteText(csv, "0009,0.1,0.2\n");
  EXPECT_THROW(SequenceReader{folder}, SequenceError);
  WriteText(csv, "0002.png,0.5,0.25\n");  // file names are accepted, header optional
  SequenceReader reader(folder);
  EXPECT_EQ(reader.Read(1).timestamp_right, 0.25);
  EXPECT_EQ(reader.Read(0).timestamp_right, 0.0);
}

TEST(SequenceFolder, RejectsColourAndMismatchedImages) {
  const std::string folder = FreshFolder("colour");
  fs::create_directories(fs::path(folder) / "left");
  fs::create_directories(fs::path(folder) / "right");
  cv::imwrite((fs::path(folder) / "left" / "x.png").string(), cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(9)));
  cv::imwrite((fs::path(folder) / "right" / "x.png").string(), cv::Mat(8, 8, CV_8UC1, cv::Scalar(9)));
  cv::imwrite((fs::path(folder) / "left" / "y.png").string(), cv::Mat(8, 8, CV_8UC1, cv::Scalar(9)));
  cv::imwrite((fs::path(folder) / "right" / "y.png").string(), cv::Mat(9, 8, CV_8UC1, cv::Scalar(9)));
  SequenceReader reader(folder);
  EXPECT_THROW(reader.Read(0), SequenceError);
  try {
    reader.Read(1);
    FAIL();
  } catch (const SequenceError& e) {
    EXPECT_NE(std::string(e.what()).find("differs"), std::string::npos) << e.what();
  }
}

TEST(SequenceFolder, RoundTripsRigToolsAndTruth) {
  const std::string folder = FreshFolder("simulated");
  const StereoRig rig = PaperRig();
  const std::vector<ToolDefinition> tools = {PaperTool('A'), PaperTool('B')};
  TrackedFrame truth;
  truth.frame = "000000";
  truth.timestamp = 0.5;
  ToolPose pose;
  pose.name = "ToolA";
  pose.visible = true;
  pose.tracker_from_tool.translation() = Eigen::Vector3d(200, 10, 1500);
  pose.tip = Eigen::Vector3d(1, 2, 3);
  pose.markers = {Eigen::Vector3d(4, 5, 6), std::nullopt};
  truth.tools = {pose};
  {
    SequenceWriter writer(folder);
    writer.WriteRig(rig);
    writer.WriteTools(tools);
    writer.AppendTruth(truth);
    truth.frame = "000001";
    writer.AppendTruth(truth);
  }
  SequenceReader reader(folder);
  EXPECT_EQ(reader.size(), 0u);
  ASSERT_TRUE(reader.has_rig() && reader.has_tools() && reader.has_truth());
  const StereoRig loaded = reader.LoadRig();
  EXPECT_LT((loaded.right_from_left.matrix() - rig.right_from_left.matrix()).norm(), 1e-6);
  EXPECT_LT((loaded.left.camera_matrix() - rig.left.camera_matrix()).norm(), 1e-6);
  const auto loaded_tools = reader.LoadTools();
  ASSERT_EQ(loaded_tools.size(), 2u);
  EXPECT_EQ(loaded_tools[1].name, "ToolB");
  EXPECT_LT((loaded_tools[1].markers[2] - tools[1].markers[2]).norm(), 1e-9);
  const auto frames = reader.LoadTruth();
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[1].frame, "000001");
  EXPECT_FALSE(frames[0].tools[0].markers[1].has_value());
}

}  // namespace
}  // namespace nir
