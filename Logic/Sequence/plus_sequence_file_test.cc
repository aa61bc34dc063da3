#include "Sequence/plus_sequence_file.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "Sequence/tracking_jsonl.h"
#include "Testing/random_draws.h"

namespace nir {
namespace {
namespace fs = std::filesystem;

const std::string kPlusData = std::string(NIR_TEST_DATA_DIR) + "/plus/";

std::string TempPath(const std::string& name) {
  const fs::path dir = fs::path(NIR_TEST_TMP_DIR) / "plus_sequence";
  fs::create_directories(dir);
  fs::remove(dir / name);
  return (dir / name).string();
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string ReadErrorOf(const std::string& path) {
  try {
    PlusSequenceToTrackedFrames(ReadPlusSequence(path));
  } catch (const PlusSequenceError& e) {
    return e.what();
  }
  return "";
}

// Frames with every kind of value a tracking run gives: random rotations and digits that need all 17
// significant figures, a tool that is not visible, unseen markers, tips, tip errors, stray markers.
std::vector<TrackedFrame> RandomFrames(int count) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 100.0);
  std::vector<TrackedFrame> frames;
  for (int i = 0; i < count; ++i) {
    TrackedFrame frame;
    frame.frame = "frame " + std::to_string(i);
    frame.timestamp = 1000.0 + i / 60.0;
    for (const char* name : {"Stylus", "Ref"}) {
      ToolPose pose;
      pose.name = name;
      pose.visible = !(i % 3 == 1 && std::string(name) == "Ref");
      const Eigen::Vector4d wxyz = testing::DrawVector4(normal, rng);
      Eigen::Quaterniond q(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
      q.normalize();
      pose.tracker_from_tool.linear() = q.toRotationMatrix();
      pose.tracker_from_tool.translation() = testing::DrawVector3(normal, rng) + Eigen::Vector3d(0, 0, 1500.0);
      if (pose.visible) {
        pose.fre_mm = std::abs(normal(rng)) / 1000.0;
        if (std::string(name) == "Stylus") {
          pose.tip = pose.tracker_from_tool * Eigen::Vector3d(0, 0, -150.0);
          pose.tip_error_mm = i % 2 ? std::abs(normal(rng)) / 500.0 : 0.0;
        }
      }
      for (int m = 0; m < 4; ++m) {
        if (m == i % 4)
          pose.markers.emplace_back(std::nullopt);
        else
          pose.markers.emplace_back(testing::DrawVector3(normal, rng));
      }
      frame.tools.push_back(pose);
    }
    if (i % 2 == 0) frame.stray_markers.emplace_back(normal(rng), -0.0, 1e-300);
    frames.push_back(frame);
  }
  return frames;
}

std::vector<PlusSequenceTool> StylusAndRef() { return {{"Stylus", true}, {"Ref", false}}; }

TEST(PlusSequenceFile, RoundTripIsExactToTheLastDigit) {
  const std::vector<TrackedFrame> frames = RandomFrames(12);
  const std::string path = TempPath("round_trip.igs.mha");
  WritePlusSequence(path, StylusAndRef(), frames);
  const std::vector<TrackedFrame> read = PlusSequenceToTrackedFrames(ReadPlusSequence(path));
  ASSERT_EQ(read.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    // The JSON Lines text of the frame read back equals the original's, character for character.
    EXPECT_EQ(TrackedFrameToJsonLine(read[i]), TrackedFrameToJsonLine(frames[i])) << "frame " << i;
    for (std::size_t t = 0; t < 2; ++t)
      if (frames[i].tools[t].visible)
        EXPECT_EQ(read[i].tools[t].tracker_from_tool.matrix(), frames[i].tools[t].tracker_from_tool.matrix());
  }
}

TEST(PlusSequenceFile, WritesTheFieldsSlicerAndPlusRead) {
  const std::vector<TrackedFrame> frames = RandomFrames(3);
  const std::string path = TempPath("fields.igs.mha");
  WritePlusSequence(path, StylusAndRef(), frames);
  const std::string text = ReadText(path);
  // vtkIGSIOMetaImageSequenceIO: ObjectType first, NDims second, ElementDataFile last; tracker only:
  // Slicer's "DimSize = 0 0 N" and no pixel data after the header.
  EXPECT_EQ(text.rfind("ObjectType = Image\nNDims = 3\n", 0), 0u);
  const std::string trailer = "ElementDataFile = LOCAL\n";
  ASSERT_GE(text.size(), trailer.size());
  EXPECT_EQ(text.substr(text.size() - trailer.size()), trailer);
  EXPECT_NE(text.find("\nKinds = domain domain list\n"), std::string::npos);
  const auto dim = text.find("\nDimSize = 0 0 ");
  ASSERT_NE(dim, std::string::npos);
  EXPECT_EQ(std::stoi(text.substr(dim + 15, text.find('\n', dim + 1) - dim - 15)), 3);
  // Frame 1: Ref not visible: identity and MISSING, never a stale matrix marked OK.
  EXPECT_NE(text.find("Seq_Frame0001_RefToTrackerTransform = 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n"
                      "Seq_Frame0001_RefToTrackerTransformStatus = MISSING\n"),
            std::string::npos);
  EXPECT_NE(text.find("Seq_Frame0000_RefToTrackerTransformStatus = OK\n"), std::string::npos);
  EXPECT_NE(text.find("Seq_Frame0002_Timestamp = "), std::string::npos);
  EXPECT_NE(text.find("Seq_Frame0000_StylusTipToTrackerTransform = "), std::string::npos);
  // Every transform value is 16 numbers (what vtkAddonMathUtilities::FromString needs in Slicer).
  std::istringstream lines(text);
  int transforms = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.find("Transform = ") == std::string::npos) continue;
    std::istringstream values(line.substr(line.find('=') + 1));
    int n = 0;
    for (double v; values >> v;) ++n;
    EXPECT_EQ(n, 16) << line;
    ++transforms;
  }
  EXPECT_EQ(transforms, 3 * 3);  // per frame: Stylus, StylusTip, Ref
  // The tip transform: rotation of the tool, translation the tip.
  const PlusSequence sequence = ReadPlusSequence(path);
  const auto tip = PlusTransform(sequence, sequence.frames[0], "StylusTipToTracker");
  ASSERT_TRUE(tip);
  EXPECT_EQ(tip->translation(), *frames[0].tools[0].tip);
  EXPECT_EQ(tip->linear(), frames[0].tools[0].tracker_from_tool.linear());
}

TEST(PlusSequenceFile, EveryAppendedFrameIsReadableBeforeClose) {
  const std::vector<TrackedFrame> frames = RandomFrames(5);
  const std::string path = TempPath("incremental.igs.mha");
  PlusSequenceWriter writer(path, StylusAndRef());
  EXPECT_THROW(ReadPlusSequence(path), PlusSequenceError);  // no frame yet: said so, not a crash
  for (std::size_t i = 0; i < frames.size(); ++i) {
    writer.Append(frames[i]);
    const std::vector<TrackedFrame> read = PlusSequenceToTrackedFrames(ReadPlusSequence(path));
    ASSERT_EQ(read.size(), i + 1);
    EXPECT_EQ(TrackedFrameToJsonLine(read.back()), TrackedFrameToJsonLine(frames[i]));
    EXPECT_EQ(writer.frames_written(), i + 1);
  }
  writer.Close();
  EXPECT_THROW(writer.Append(frames[0]), PlusSequenceError);
}

TEST(PlusSequenceFile, AKilledRecorderLeavesEveryFrameReadable) {
  const std::vector<TrackedFrame> frames = RandomFrames(7);
  const std::string path = TempPath("killed.igs.mha");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    PlusSequenceWriter writer(path, StylusAndRef());
    for (const auto& frame : frames) writer.Append(frame);
    ::kill(::getpid(), SIGKILL);  // no Close, no destructor
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));
  const std::vector<TrackedFrame> read = PlusSequenceToTrackedFrames(ReadPlusSequence(path));
  ASSERT_EQ(read.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i)
    EXPECT_EQ(TrackedFrameToJsonLine(read[i]), TrackedFrameToJsonLine(frames[i]));
}

// PLUS's own test files (PlusLibData TestImages/): values compared with what the files were made from.
TEST(PlusSequenceFile, ReadsPlusSyntheticTrackerBuffer) {
  const PlusSequence sequence = ReadPlusSequence(kPlusData + "SyntheticTrackerBuffer20.igs.mha");
  EXPECT_EQ(sequence.transform_names, std::vector<std::string>{"ToolToTracker"});
  const std::vector<TrackedFrame> frames = PlusSequenceToTrackedFrames(sequence, {"Tool"});
  ASSERT_EQ(frames.size(), 20u);
  // The synthetic motion: every 0.5 s from 1 s, x = 10, y = 20, z rising 30..39 then back to 31; frames
  // 3-6 and 9 turned by the rotation with rows (0.36 0.48 -0.8) (-0.8 0.6 0) (0.48 0.64 0.6).
  Eigen::Matrix3d turned;
  turned << 0.36, 0.48, -0.8, -0.8, 0.6, 0, 0.48, 0.64, 0.6;
  for (int i = 0; i < 20; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(frames[i].frame, (i < 10 ? "000" : "00") + std::to_string(i));
    EXPECT_DOUBLE_EQ(frames[i].timestamp, 1.0 + 0.5 * i);
    ASSERT_EQ(frames[i].tools.size(), 1u);
    const ToolPose& tool = frames[i].tools[0];
    EXPECT_EQ(tool.name, "Tool");
    ASSERT_TRUE(tool.visible);
    const double z = i < 10 ? 30 + i : std::max(31, 48 - i);
    EXPECT_EQ(tool.tracker_from_tool.translation(), Eigen::Vector3d(10, 20, z));
    const bool is_turned = (i >= 3 && i <= 6) || i == 9;
    const Eigen::Matrix3d expected = is_turned ? turned : Eigen::Matrix3d(Eigen::Matrix3d::Identity());
    EXPECT_EQ(tool.tracker_from_tool.linear(), expected);
  }
}

TEST(PlusSequenceFile, ReadsPlusProstateTrackerFile) {
  const std::vector<TrackedFrame> frames =
      PlusSequenceToTrackedFrames(ReadPlusSequence(kPlusData + "Prostate10_tracker.igs.mha"));
  ASSERT_EQ(frames.size(), 10u);
  Eigen::Matrix4d first, last;  // Seq_Frame0000 and Seq_Frame0009 as printed in the file
  first << -0.208747, -0.972904, 0.0993168, 229.828, 0.481211, -0.190655, -0.855521, -44.6484, 0.851242, -0.130739,
      0.50794, -25.0031, 0, 0, 0, 1;
  last << -0.201071, -0.973876, 0.105558, 231.725, 0.374602, -0.176217, -0.910271, -45.0949, 0.905029, -0.143353,
      0.400239, -23.7923, 0, 0, 0, 1;
  // Printed with 6 digits: read as the nearest rotation, within the printing's rounding.
  for (const auto& [pose, printed] : {std::pair{frames[0].tools[0].tracker_from_tool, first},
                                      std::pair{frames[9].tools[0].tracker_from_tool, last}}) {
    EXPECT_EQ(pose.translation(), (printed.topRightCorner<3, 1>()));
    EXPECT_LT((pose.linear() - printed.topLeftCorner<3, 3>()).cwiseAbs().maxCoeff(), 2e-4);
    EXPECT_LT((pose.linear().transpose() * pose.linear() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(),
              1e-12);
  }
  for (int i = 0; i < 10; ++i) {
    EXPECT_TRUE(frames[i].tools[0].visible);  // "OK " with a trailing space in the file
    EXPECT_DOUBLE_EQ(frames[i].timestamp, 1.0 + 0.5 * i);
  }
}

TEST(PlusSequenceFile, SkipsTheImagesOfATrackedUltrasoundFile) {
  const PlusSequence sequence = ReadPlusSequence(kPlusData + "NwirePhantomFreehandCropped.igs.mha");
  EXPECT_TRUE(sequence.has_image_data);  // DimSize = 200 150 20, compressed pixels after the header
  EXPECT_EQ(sequence.header.at("CompressedData"), "True");
  EXPECT_EQ(sequence.transform_names, (std::vector<std::string>{"ImageToCroppedImage", "ProbeToTracker",
                                                                "ReferenceToTracker", "StylusToTracker"}));
  const std::vector<TrackedFrame> frames = PlusSequenceToTrackedFrames(sequence);
  ASSERT_EQ(frames.size(), 20u);  // one per image (DimSize's third value)
  ASSERT_EQ(frames[0].tools.size(), 3u);
  EXPECT_EQ(frames[0].tools[0].name, "Probe");
  EXPECT_EQ(frames[0].tools[2].name, "Stylus");
  Eigen::Matrix4d probe_last;  // Seq_Frame0019_ProbeToTrackerTransform as printed
  probe_last << 0.952419, -0.270982, 0.139519, -189.989, 0.272804, 0.96205, 0.0062689, -96.1501, -0.135922,
      0.0320906, 0.9902, -1942.62, 0, 0, 0, 1;
  const Eigen::Isometry3d& probe = frames[19].tools[0].tracker_from_tool;
  EXPECT_EQ(probe.translation(), (probe_last.topRightCorner<3, 1>()));
  EXPECT_LT((probe.linear() - probe_last.topLeftCorner<3, 3>()).cwiseAbs().maxCoeff(), 2e-4);
  EXPECT_DOUBLE_EQ(frames[19].timestamp, 347.658686);
  for (const TrackedFrame& frame : frames) {
    EXPECT_TRUE(frame.tools[0].visible);
    EXPECT_TRUE(frame.tools[1].visible);
    EXPECT_FALSE(frame.tools[2].visible);  // StylusToTrackerTransformStatus = INVALID in every frame
  }
  const auto cropped = PlusTransform(sequence, sequence.frames[0], "ImageToCroppedImage");
  ASSERT_TRUE(cropped);
  EXPECT_EQ(cropped->translation(), Eigen::Vector3d(-335, -285, 0));
}

TEST(PlusSequenceFile, ReadsACompressedOnePixelSimulatorFile) {
  const PlusSequence sequence =
      ReadPlusSequence(kPlusData + "UsSimulatorOutputSpinePhantom2CurvilinearBaselineNoUSCompressed.igs.mha");
  EXPECT_FALSE(sequence.has_image_data);  // DimSize = 1 1 15: PLUS's placeholder pixels
  const std::vector<TrackedFrame> frames = PlusSequenceToTrackedFrames(sequence, {"Stylus"});
  ASSERT_EQ(frames.size(), 15u);
  EXPECT_DOUBLE_EQ(frames[0].timestamp, 692.532329);
  EXPECT_EQ(frames[0].tools[0].tracker_from_tool.translation(), Eigen::Vector3d(226.479, -15.627, 115.416));
  // A full transform name is accepted as well as a tool name.
  EXPECT_EQ(PlusSequenceToTrackedFrames(sequence, {"StylusToTrackerTransform"})[3].tools[0].tracker_from_tool.matrix(),
            frames[3].tools[0].tracker_from_tool.matrix());
}

TEST(PlusSequenceFile, BadFilesGiveOneLineNamingTheField) {
  const std::vector<TrackedFrame> frames = RandomFrames(3);
  const std::string good = TempPath("good.igs.mha");
  WritePlusSequence(good, StylusAndRef(), frames);
  const std::string text = ReadText(good);

  const std::string truncated = TempPath("truncated.igs.mha");
  WriteText(truncated, text.substr(0, text.size() / 2));
  EXPECT_NE(ReadErrorOf(truncated).find("ElementDataFile: missing"), std::string::npos) << ReadErrorOf(truncated);

  auto replaced = [&](const std::string& from, const std::string& to, const std::string& name) {
    std::string changed = text;
    const auto at = changed.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    changed.replace(at, from.size(), to);
    const std::string path = TempPath(name);
    WriteText(path, changed);
    return ReadErrorOf(path);
  };
  const std::string stylus_line = "Seq_Frame0001_StylusToTrackerTransform = ";
  const auto start = text.find(stylus_line);
  const std::string value = text.substr(start + stylus_line.size(), text.find('\n', start) - start - stylus_line.size());
  std::string fifteen = value.substr(0, value.rfind(' '));
  std::string error = replaced(stylus_line + value, stylus_line + fifteen, "fifteen.igs.mha");
  EXPECT_NE(error.find("Seq_Frame0001_StylusToTrackerTransform: 15 numbers, expected 16"), std::string::npos) << error;
  error = replaced(stylus_line + value, stylus_line + "2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1", "scaled.igs.mha");
  EXPECT_NE(error.find("Seq_Frame0001_StylusToTrackerTransform: status OK but not a rigid transform"),
            std::string::npos)
      << error;
  error = replaced(stylus_line + value, stylus_line + "1 0 0 x 0 1 0 0 0 0 1 0 0 0 0 1", "letter.igs.mha");
  EXPECT_NE(error.find("Seq_Frame0001_StylusToTrackerTransform: 'x' is not a number"), std::string::npos) << error;
  error = replaced("Seq_Frame0002_Timestamp", "Seq_Frame0002_Timestump", "no_timestamp.igs.mha");
  EXPECT_NE(error.find("Seq_Frame0002_Timestamp: missing"), std::string::npos) << error;
  error = replaced("Seq_Frame0002_Timestamp", "Seq_FrameX_Timestamp", "bad_number.igs.mha");
  EXPECT_NE(error.find("Seq_FrameX_Timestamp: expected Seq_Frame<number>_<field>"), std::string::npos) << error;
  error = replaced("ObjectType = Image", "ObjectType = Scene", "not_image.igs.mha");
  EXPECT_NE(error.find("ObjectType"), std::string::npos) << error;

  const std::string png = TempPath("binary.igs.mha");
  WriteText(png, std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16));
  EXPECT_NE(ReadErrorOf(png).find("expected 'name = value'"), std::string::npos) << ReadErrorOf(png);
  EXPECT_NE(ReadErrorOf(TempPath("absent.igs.mha")).find("cannot open"), std::string::npos);
  // A tool the file does not have: the message lists the transforms it has.
  try {
    PlusSequenceToTrackedFrames(ReadPlusSequence(good), {"Probe"});
    FAIL();
  } catch (const PlusSequenceError& e) {
    EXPECT_NE(std::string(e.what()).find("ProbeToTrackerTransform: in no frame (transforms: StylusToTracker, "
                                         "StylusTipToTracker, RefToTracker)"),
              std::string::npos)
        << e.what();
  }
  for (const std::string& message : {ReadErrorOf(truncated), ReadErrorOf(png)})
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST(PlusSequenceFile, ToolNamesAndPaths) {
  EXPECT_EQ(PlusTransformNameForTool("Stylus"), "StylusToTracker");
  EXPECT_EQ(PlusTransformNameForTool("StylusToReference"), "StylusToReference");
  EXPECT_EQ(PlusTransformNameForTool("ProbeToTrackerTransform"), "ProbeToTracker");
  EXPECT_EQ(PlusTransformNameForTool("Tomato"), "TomatoToTracker");
  EXPECT_TRUE(IsPlusSequencePath("run.igs.mha"));
  EXPECT_TRUE(IsPlusSequencePath("RUN.SEQ.MHA"));
  EXPECT_FALSE(IsPlusSequencePath("run.jsonl"));
  EXPECT_THROW(PlusSequenceWriter(TempPath("bad_name.igs.mha"), {{"ToolToRef", false}}), PlusSequenceError);
  // Poses relative to a reference tool: StylusToRef, read back by that transform's name.
  const std::vector<TrackedFrame> frames = RandomFrames(2);
  const std::string path = TempPath("to_ref.igs.mha");
  {
    PlusSequenceWriter writer(path, {{"Stylus", true}}, "Ref");
    for (const auto& frame : frames) writer.Append(frame);
  }  // the destructor closes
  const PlusSequence sequence = ReadPlusSequence(path);
  EXPECT_EQ(sequence.transform_names, (std::vector<std::string>{"StylusToRef", "StylusTipToRef"}));
  const std::vector<TrackedFrame> read = PlusSequenceToTrackedFrames(sequence, {"StylusToRef"});
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[0].tools[0].name, "Stylus");
  EXPECT_EQ(read[0].tools[0].tracker_from_tool.matrix(), frames[0].tools[0].tracker_from_tool.matrix());
  EXPECT_EQ(*read[0].tools[0].tip, *frames[0].tools[0].tip);
}

}  // namespace
}  // namespace nir
