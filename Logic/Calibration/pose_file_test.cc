// Pose files of `nirtrack pivot`: written here by hand, read back.
#include "Calibration/pose_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace nir {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::path(NIR_TEST_TMP_DIR) / "pose_file" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void WriteText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

TEST(PoseFile, ParsesRowMajorMatrix) {
  // 90 deg about z, translation (1, 2, 3): p_tracker = M p_tool.
  const Eigen::Isometry3d pose =
      ParsePoseMatrix("0 -1 0 1\n1 0 0 2\n0 0 1 3\n0 0 0 1\n", "test");
  EXPECT_TRUE((pose * Eigen::Vector3d(1, 0, 0)).isApprox(Eigen::Vector3d(1, 3, 3)));
  EXPECT_TRUE(pose.translation().isApprox(Eigen::Vector3d(1, 2, 3)));
}

TEST(PoseFile, RejectsBadMatrices) {
  EXPECT_THROW(ParsePoseMatrix("1 0 0 0 0 1 0 0 0 0 1 0", "short"), PoseFileError);
  EXPECT_THROW(ParsePoseMatrix("1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 2", "row"), PoseFileError);
  EXPECT_THROW(ParsePoseMatrix("2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1", "scale"), PoseFileError);
  EXPECT_THROW(ParsePoseMatrix("1 0 0 0 0 1 0 0 0 0 1 x 0 0 0 1", "word"), PoseFileError);
  try {
    ParsePoseMatrix("1 0 0", "poses.csv:7");
    FAIL();
  } catch (const PoseFileError& e) {
    EXPECT_NE(std::string(e.what()).find("poses.csv:7"), std::string::npos);
  }
}

TEST(PoseFile, ReadsFolderCsvAndJsonLines) {
  const fs::path dir = TempDir("formats");
  fs::create_directories(dir / "matrices");
  WriteText(dir / "matrices" / "002.txt", "1 0 0 20\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  WriteText(dir / "matrices" / "001.txt", "[[1, 0, 0, 10], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]");
  const LoadedPoses folder = LoadPoses((dir / "matrices").string());
  ASSERT_EQ(folder.tracker_from_tool.size(), 2u);
  EXPECT_DOUBLE_EQ(folder.tracker_from_tool[0].translation().x(), 10.0);  // sorted by name
  EXPECT_EQ(folder.labels[1], "002.txt");

  WriteText(dir / "poses.csv",
            "m00,m01,m02,m03,m10,m11,m12,m13,m20,m21,m22,m23,m30,m31,m32,m33\n"
            "# comment\n1,0,0,5,0,1,0,6,0,0,1,7,0,0,0,1\n\n1,0,0,8,0,1,0,9,0,0,1,10,0,0,0,1\n");
  const LoadedPoses csv = LoadPoses((dir / "poses.csv").string());
  ASSERT_EQ(csv.tracker_from_tool.size(), 2u);
  EXPECT_TRUE(csv.tracker_from_tool[1].translation().isApprox(Eigen::Vector3d(8, 9, 10)));

  WriteText(dir / "bad.csv", "1,0,0,5,0,1,0,6,0,0,1,7,0,0,0,1\n1,0,0,5\n");
  try {
    LoadPoses((dir / "bad.csv").string());
    FAIL();
  } catch (const PoseFileError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:2"), std::string::npos) << e.what();
  }

  WriteText(dir / "track.jsonl",
            R"({"frame":"0000","timestamp":0,"tools":[{"name":"Stylus","visible":true,"matrix":[[1,0,0,1],[0,1,0,2],[0,0,1,3],[0,0,0,1]]},{"name":"Ref","visible":false}],"stray_markers":[]})"
            "\n"
            R"({"frame":"0001","timestamp":0.1,"tools":[{"name":"Stylus","visible":false},{"name":"Ref","visible":false}],"stray_markers":[]})"
            "\n");
  const LoadedPoses jsonl = LoadPoses((dir / "track.jsonl").string(), "Stylus");
  ASSERT_EQ(jsonl.tracker_from_tool.size(), 1u);
  EXPECT_EQ(jsonl.skipped_not_visible, 1);
  EXPECT_EQ(jsonl.labels[0], "0000");
  EXPECT_TRUE(jsonl.tracker_from_tool[0].translation().isApprox(Eigen::Vector3d(1, 2, 3)));
  EXPECT_THROW(LoadPoses((dir / "track.jsonl").string()), PoseFileError);            // no --tool
  EXPECT_THROW(LoadPoses((dir / "track.jsonl").string(), "Pointer"), PoseFileError);  // unknown
  EXPECT_THROW(LoadPoses((dir / "missing.csv").string()), PoseFileError);
}

// Found by fuzz_pivot_input (regressions/fuzz_pivot_input/jsonl_control_character.bin): a malformed
// JSON Lines line escaped LoadPoses as a plain std::runtime_error instead of its PoseFileError.
TEST(PoseFile, AMalformedJsonLinesLineIsAPoseFileErrorNamingTheLine) {
  const fs::path file = TempDir("malformed_jsonl") / "poses.jsonl";
  WriteText(file, "{\"frame\":\"0\",\"tools\":[{\"name\":\"ToolA\",\"visible\":false}]}\n"
                  "{\"frame\":\"1\",\"tools\":[{\"name\":\"ToolA\",\"matrix\x1a\":[]}]}\n");
  try {
    LoadPoses(file.string(), "ToolA");
    FAIL() << "accepted " << file;
  } catch (const PoseFileError& e) {
    EXPECT_NE(std::string(e.what()).find("poses.jsonl:2"), std::string::npos) << e.what();
  }
}

TEST(PoseFile, ReadsPlusSequences) {
  const fs::path dir = TempDir("plus");
  // Two tools; Stylus MISSING in frame 1 (with a matrix that must not be used).
  WriteText(dir / "poses.igs.mha",
            "ObjectType = Image\nNDims = 3\nDimSize = 0 0 3\n"
            "Seq_Frame0000_StylusToTrackerTransform = 0 -1 0 1 1 0 0 2 0 0 1 3 0 0 0 1\n"
            "Seq_Frame0000_StylusToTrackerTransformStatus = OK\n"
            "Seq_Frame0000_RefToTrackerTransform = 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n"
            "Seq_Frame0000_RefToTrackerTransformStatus = OK\nSeq_Frame0000_Timestamp = 0\n"
            "Seq_Frame0001_StylusToTrackerTransform = 1 0 0 99 0 1 0 0 0 0 1 0 0 0 0 1\n"
            "Seq_Frame0001_StylusToTrackerTransformStatus = MISSING\nSeq_Frame0001_Timestamp = 0.1\n"
            "Seq_Frame0002_StylusToTrackerTransform = 1 0 0 4 0 1 0 5 0 0 1 6 0 0 0 1\n"
            "Seq_Frame0002_StylusToTrackerTransformStatus = OK\nSeq_Frame0002_FrameName = last\n"
            "Seq_Frame0002_Timestamp = 0.2\nElementDataFile = LOCAL\n");
  const LoadedPoses poses = LoadPoses((dir / "poses.igs.mha").string(), "Stylus");
  ASSERT_EQ(poses.tracker_from_tool.size(), 2u);
  EXPECT_EQ(poses.skipped_not_visible, 1);
  EXPECT_TRUE((poses.tracker_from_tool[0] * Eigen::Vector3d(1, 0, 0)).isApprox(Eigen::Vector3d(1, 3, 3)));
  EXPECT_TRUE(poses.tracker_from_tool[1].translation().isApprox(Eigen::Vector3d(4, 5, 6)));
  EXPECT_EQ(poses.labels, (std::vector<std::string>{"frame 0", "last"}));
  // The full transform name works too; without a name, two <Tool>ToTracker transforms are ambiguous.
  EXPECT_EQ(LoadPoses((dir / "poses.igs.mha").string(), "StylusToTracker").tracker_from_tool.size(), 2u);
  try {
    LoadPoses((dir / "poses.igs.mha").string());
    FAIL();
  } catch (const PoseFileError& e) {
    EXPECT_NE(std::string(e.what()).find("choose the transform with --tool (the file has: StylusToTracker, "
                                         "RefToTracker)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(LoadPoses((dir / "poses.igs.mha").string(), "Probe"), PoseFileError);
  WriteText(dir / "cut.seq.mha", "ObjectType = Image\nSeq_Frame0000_StylusToTrackerTransform = 1 0");
  try {
    LoadPoses((dir / "cut.seq.mha").string(), "Stylus");
    FAIL();
  } catch (const PoseFileError& e) {
    EXPECT_NE(std::string(e.what()).find("ElementDataFile: missing"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace nir
