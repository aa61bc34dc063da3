#include "Sequence/sequence_folder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "Sequence/tracking_jsonl.h"
#include "Sequence/sequence_messages.h"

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

TEST(SequenceFolder, ConvertsColourAndRejectsMismatchedImages) {
  const std::string folder = FreshFolder("colour");
  fs::create_directories(fs::path(folder) / "left");
  fs::create_directories(fs::path(folder) / "right");
  cv::imwrite((fs::path(folder) / "left" / "x.png").string(), cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(9)));
  cv::imwrite((fs::path(folder) / "right" / "x.png").string(), cv::Mat(8, 8, CV_8UC1, cv::Scalar(9)));
  cv::imwrite((fs::path(folder) / "left" / "y.png").string(), cv::Mat(8, 8, CV_8UC1, cv::Scalar(9)));
  cv::imwrite((fs::path(folder) / "right" / "y.png").string(), cv::Mat(9, 8, CV_8UC1, cv::Scalar(9)));
  SequenceReader reader(folder);
  const StereoFrame colour = reader.Read(0);  // colour converted to grey (a notice on stderr)
  EXPECT_EQ(colour.left.type(), CV_8UC1);
  EXPECT_EQ(cv::norm(colour.left, cv::Mat(8, 8, CV_8UC1, cv::Scalar(9)), cv::NORM_INF), 0.0);
  try {
    reader.Read(1);
    FAIL();
  } catch (const SequenceError& e) {
    EXPECT_NE(std::string(e.what()).find("differs"), std::string::npos) << e.what();
  }
}

void MakeSides(const std::string& folder) {
  fs::create_directories(fs::path(folder) / "left");
  fs::create_directories(fs::path(folder) / "right");
}

TEST(SequenceFolder, ReadsJpegBmpAndColourJpeg) {
  const std::string folder = FreshFolder("kinds");
  MakeSides(folder);
  const cv::Mat grey = Pattern(CV_8UC1, 3);
  for (const char* side : {"left", "right"}) {
    cv::imwrite((fs::path(folder) / side / "a.bmp").string(), grey);
    cv::imwrite((fs::path(folder) / side / "b.jpg").string(), grey, {cv::IMWRITE_JPEG_QUALITY, 100});
    // Pure red (BGR 0, 0, 255): grey 0.299 * 255 = 76 (cv::COLOR_BGR2GRAY, ITU-R BT.601).
    cv::imwrite((fs::path(folder) / side / "c.jpeg").string(), cv::Mat(48, 64, CV_8UC3, cv::Scalar(0, 0, 255)),
                {cv::IMWRITE_JPEG_QUALITY, 100});
  }
  SequenceReader reader(folder);
  ASSERT_EQ(reader.frame_names(), (std::vector<std::string>{"a", "b", "c"}));
  ExpectSameImage(reader.Read(0).left, grey);  // BMP is lossless
  const StereoFrame jpeg = reader.Read(1);
  EXPECT_EQ(jpeg.left.type(), CV_8UC1);
  EXPECT_LT(cv::norm(jpeg.left, grey, cv::NORM_L1) / grey.total(), 8.0);  // JPEG at quality 100: close
  const StereoFrame red = reader.Read(2);
  ASSERT_EQ(red.right.type(), CV_8UC1);
  EXPECT_NEAR(cv::mean(red.right)[0], 76.0, 2.0);
}

TEST(SequenceFolder, PairsOpenCvStereoSamplesByNumber) {
  // OpenCV's samples/data layout: one folder, left01.jpg ... right14.jpg (no pair 10).
  SequenceReader flat(std::string(NIR_TEST_DATA_DIR) + "/opencv-stereo");
  ASSERT_EQ(flat.size(), 13u);
  EXPECT_EQ(flat.frame_names().front(), "01");
  EXPECT_EQ(flat.frame_names().back(), "14");
  EXPECT_EQ(std::count(flat.frame_names().begin(), flat.frame_names().end(), "10"), 0);
  const StereoFrame frame = flat.Read(0);
  EXPECT_EQ(frame.left.size(), cv::Size(640, 480));
  EXPECT_EQ(frame.left.type(), CV_8UC1);
  // The same files sorted into left/ and right/, keeping their names.
  const std::string folder = FreshFolder("sides_named");
  MakeSides(folder);
  for (const char* n : {"01", "02"}) {
    for (const char* side : {"left", "right"})
      fs::copy_file(std::string(NIR_TEST_DATA_DIR) + "/opencv-stereo/" + side + n + ".jpg",
                    fs::path(folder) / side / (std::string(side) + n + ".jpg"));
  }
  SequenceReader sides(folder);
  EXPECT_EQ(sides.frame_names(), (std::vector<std::string>{"01", "02"}));
  EXPECT_EQ(cv::norm(sides.Read(1).right, flat.Read(1).right, cv::NORM_INF), 0.0);
}

TEST(SequenceFolder, UnsupportedKindSaysWhatItFoundAndWhatIsAccepted) {
  const std::string folder = FreshFolder("unsupported");
  MakeSides(folder);
  for (const char* name : {"a.gif", "b.gif", "notes.txt"}) {
    WriteText(fs::path(folder) / "left" / name, "x");
    WriteText(fs::path(folder) / "right" / name, "x");
  }
  try {
    SequenceReader reader(folder);
    FAIL();
  } catch (const SequenceError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("found 3 files (.gif: 2, .txt: 1); accepted: .png .tif .tiff .jpg .jpeg"),
              std::string::npos)
        << message;
    EXPECT_NE(message.find(".bmp"), std::string::npos);
    EXPECT_EQ(message.find('\n'), std::string::npos);
  }
  const std::string empty = FreshFolder("empty_sides");
  MakeSides(empty);
  EXPECT_EQ(SequenceReader(empty).size(), 0u);
  EXPECT_NE(NoFramesMessage(empty).find("sequence has no frames (no image in left/ and right/; accepted: .png"),
            std::string::npos);
  // A JPEG that is not one: the file is named.
  const std::string broken = FreshFolder("broken_jpeg");
  MakeSides(broken);
  WriteText(fs::path(broken) / "left" / "0001.jpg", "not a jpeg");
  WriteText(fs::path(broken) / "right" / "0001.jpg", "not a jpeg");
  SequenceReader reader(broken);
  try {
    reader.Read(0);
    FAIL();
  } catch (const SequenceError& e) {
    EXPECT_NE(std::string(e.what()).find("0001.jpg: cannot read image"), std::string::npos) << e.what();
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
