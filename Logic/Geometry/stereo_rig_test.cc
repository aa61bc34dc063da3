// Rig files: the shipped paper rig, round trips in YAML and JSON, and every malformed file rejected with
// a message that names the key.
#include "Geometry/stereo_rig.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>

namespace nir {
namespace {

namespace fs = std::filesystem;

std::string TempPath(const std::string& name) {
  fs::create_directories(NIR_TEST_TMP_DIR "/geometry");
  return std::string(NIR_TEST_TMP_DIR "/geometry/") + name;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string PaperRigText() { return ReadText(NIR_RESOURCES_DIR "/Rigs/paper_rig.yml"); }

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = TempPath(name);
  std::ofstream(path) << text;
  return path;
}

void ExpectRejected(const std::string& text, const std::string& key, const std::string& name) {
  const std::string path = Write(name, text);
  try {
    LoadRig(path);
    FAIL() << "accepted a malformed rig: " << name;
  } catch (const RigFileError& e) {
    EXPECT_EQ(e.key(), key) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

// LoadRig refuses the file at `path` with an error holding `message`.
void ExpectRefusedWith(const std::string& path, const std::string& message) {
  try {
    LoadRig(path);
    ADD_FAILURE() << "accepted " << path;
  } catch (const RigFileError& e) {
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
  }
}

std::string Replace(std::string text, const std::string& pattern, const std::string& with) {
  return std::regex_replace(text, std::regex(pattern), with, std::regex_constants::format_first_only);
}

TEST(StereoRig, ShippedPaperRigIsPhysicallyConsistent) {
  const StereoRig rig = LoadRig(NIR_RESOURCES_DIR "/Rigs/paper_rig.yml");
  const StereoRig built_in = PaperRig();
  EXPECT_LT((rig.right_from_left.matrix() - built_in.right_from_left.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  // Right camera ~430 mm to the right of the left one (+x of the left camera frame), toed in.
  const Eigen::Vector3d right_centre = rig.left_from_right().translation();
  EXPECT_NEAR(right_centre.x(), 429.6, 1.0);
  EXPECT_LT(std::abs(right_centre.y()), 10.0);
  const Eigen::Vector3d right_axis = rig.left_from_right().linear() * Eigen::Vector3d::UnitZ();
  EXPECT_LT(right_axis.x(), -0.03);  // looking back toward the left camera's axis
  // Both cameras see the centre of the working volume at 1.2, 1.5 and 1.8 m.
  for (double z : {1200.0, 1500.0, 1800.0}) {
    const Eigen::Vector3d centre(215.0, 0.0, z);
    EXPECT_TRUE(rig.left.Project(centre, 50).has_value()) << z;
    EXPECT_TRUE(rig.right.Project(rig.right_from_left * centre, 50).has_value()) << z;
  }
}

TEST(StereoRig, RoundTripsThroughYamlAndJson) {
  StereoRig rig = PaperRig();
  rig.rms_reprojection_px = 0.12;
  rig.camera_serials = {"L123", "R456"};
  for (const std::string name : {"round_trip.yml", "round_trip.json"}) {
    const std::string path = TempPath(name);
    SaveRig(rig, path);
    const StereoRig back = LoadRig(path);
    EXPECT_EQ(back.left.width(), 1280);
    EXPECT_EQ(back.right.height(), 1024);
    EXPECT_LT((back.left.camera_matrix() - rig.left.camera_matrix()).cwiseAbs().maxCoeff(), 1e-12);
    for (int i = 0; i < 12; ++i) EXPECT_DOUBLE_EQ(back.right.distortion()[i], rig.right.distortion()[i]);
    EXPECT_LT((back.right_from_left.matrix() - rig.right_from_left.matrix()).cwiseAbs().maxCoeff(), 1e-12);
    ASSERT_TRUE(back.rms_reprojection_px.has_value());
    EXPECT_DOUBLE_EQ(*back.rms_reprojection_px, 0.12);
    EXPECT_EQ(back.camera_serials, rig.camera_serials);
    EXPECT_EQ(back.calibrated_at, rig.calibrated_at);
  }
}

TEST(StereoRig, AcceptsPlainJsonArrays) {
  const std::string path = Write("plain.json", R"({
    "image_width": 640, "image_height": 480,
    "K1": [[800, 0, 320], [0, 800, 240], [0, 0, 1]], "D1": [0.01, 0, 0, 0, 0],
    "K2": [800, 0, 320, 0, 800, 240, 0, 0, 1], "D2": [[0.02], [0], [0], [0], [0]],
    "R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "T": [-300, 0, 0], "rms_reprojection": 0.2 })");
  const StereoRig rig = LoadRig(path);
  EXPECT_DOUBLE_EQ(rig.right.camera_matrix()(1, 2), 240.0);
  EXPECT_DOUBLE_EQ(rig.right.distortion()[0], 0.02);
  EXPECT_DOUBLE_EQ(rig.right_from_left.translation().x(), -300.0);
  EXPECT_NEAR(rig.epipolar_tolerance_px(0.5), 4.0 * std::sqrt(2.0) * 0.2, 1e-12);
}

TEST(StereoRig, SlightlyNonOrthonormalRotationIsRepairedWithAWarning) {
  const std::string text = Replace(PaperRigText(), R"(0\.998294634886)", "0.999294634886");  // off by 1e-3
  const std::string path = Write("nearly_orthonormal.yml", text);
  RigLoadReport report;
  const StereoRig rig = LoadRig(path, &report);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("re-orthonormalised"), std::string::npos);
  const Eigen::Matrix3d r = rig.right_from_left.linear();
  EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
}

// Found by fuzz_rig_yaml: a top level that is not a map made OpenCV assert (cv::Exception), and an
// empty key inside a matrix made its parser throw std::length_error; both escaped LoadRig.
TEST(StereoRig, AFileOpenCvCannotReadKeysFromIsARigFileError) {
  for (const char* name : {"top_level_not_a_map.yml", "empty_key_length_error.yml"})
    ExpectRefusedWith(std::string(NIR_RESOURCES_DIR) + "/../Testing/Fuzz/regressions/fuzz_rig_yaml/" + name, name);
}

// Found by fuzz_rig_json: the serial "}" loaded, then SaveRig threw (OpenCV writes a value starting
// with a bracket as a structure mark). Such values are refused when the file is read.
TEST(StereoRig, AValueOpenCvCannotWriteBackIsRefusedOnLoad) {
  const std::string path =
      std::string(NIR_RESOURCES_DIR) + "/../Testing/Fuzz/regressions/fuzz_rig_json/serial_opencv_cannot_write.json";
  try {
    LoadRig(path);
    FAIL() << "accepted " << path;
  } catch (const RigFileError& e) {
    EXPECT_EQ(e.key(), "camera_serials") << e.what();
  }
}

// Found by fuzz_rig_yaml: OpenCV 4.6's YAML parser never returns on this 18-byte file (its root starts
// indented, a later line is indented less). LoadRig refuses the layout before OpenCV parses it.
TEST(StereoRig, AFileOpenCvsParserLoopsOnIsRefusedAtOnce) {
  const std::string path =
      std::string(NIR_RESOURCES_DIR) + "/../Testing/Fuzz/regressions/fuzz_rig_yaml/opencv_yaml_parser_loop.yml";
  const auto start = std::chrono::steady_clock::now();
  try {
    LoadRig(path);
    FAIL() << "accepted " << path;
  } catch (const RigFileError& e) {
    EXPECT_NE(std::string(e.what()).find("line 2: the first key must start at the left margin"), std::string::npos)
        << e.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
  // Also found by fuzz_rig_yaml: text after '---' on its line made OpenCV loop as well. The kept input's
  // line 2 holds NUL bytes too (the control-character rule below is met first).
  ExpectRefusedWith(std::string(NIR_RESOURCES_DIR) +
                        "/../Testing/Fuzz/regressions/fuzz_rig_yaml/opencv_yaml_parser_loop_after_document_start.yml",
                    "line 2: ");
  ExpectRefusedWith(Write("text_after_document_start.yml",
                          "%YAML:1.0\n--- the rig\n" + PaperRigText().substr(PaperRigText().find('\n') + 1)),
                    "line 2: nothing may follow '---'");
  // Also found by fuzz_rig_yaml: a NUL byte in a comment line. No control character is text, in any format.
  ExpectRefusedWith(std::string(NIR_RESOURCES_DIR) +
                        "/../Testing/Fuzz/regressions/fuzz_rig_yaml/opencv_yaml_parser_loop_nul_in_comment.yml",
                    "line 2: control character 0x00");
  // Also found by fuzz_rig_yaml: a document end marker ("...-") before the first key made OpenCV loop.
  ExpectRefusedWith(std::string(NIR_RESOURCES_DIR) +
                        "/../Testing/Fuzz/regressions/fuzz_rig_yaml/opencv_yaml_parser_loop_end_marker_before_first_key.yml",
                    "line 5: a rig file holds one YAML document, with no '...' end");
  const std::string json_rig = TempPath("control_character_rig.json");
  SaveRig(PaperRig(), json_rig);
  std::string json_text = ReadText(json_rig);
  json_text.insert(json_text.find('\n') + 1, std::string("\x01", 1));
  ExpectRefusedWith(Write("control_character_rig.json", json_text), "line 2: control character 0x01");
  // CRLF line ends are text.
  std::string crlf_text;
  for (const char c : PaperRigText()) crlf_text += (c == '\n') ? std::string("\r\n") : std::string(1, c);
  EXPECT_NO_THROW(LoadRig(Write("crlf_rig.yml", crlf_text)));
  // The shipped rig and a second document.
  EXPECT_NO_THROW(LoadRig(std::string(NIR_RESOURCES_DIR) + "/Rigs/paper_rig.yml"));
  const fs::path two = fs::path(NIR_TEST_TMP_DIR) / "two_documents.yml";
  std::ofstream(two) << PaperRigText() << "---\nimage_width: 640\n";
  EXPECT_THROW(LoadRig(two.string()), RigFileError);
  // The layout rules are YAML's: a JSON rig is not held to them.
  const fs::path json = fs::path(NIR_TEST_TMP_DIR) / "layout_rig.json";
  SaveRig(PaperRig(), json.string());
  EXPECT_NO_THROW(LoadRig(json.string()));
}

TEST(StereoRig, RejectsMalformedFiles) {
  const std::string good = PaperRigText();
  ExpectRejected(Replace(good, R"(0\.998294634886)", "0.958294634886"), "R", "far_from_rotation.yml");
  ExpectRejected(Replace(good, "image_width: 1280", ""), "image_width", "no_width.yml");
  ExpectRejected(Replace(good, "image_height: 1024", "image_height: -4"), "image_height", "negative_height.yml");
  ExpectRejected(Replace(good, "image_width: 1280", "image_width: wide"), "image_width", "text_width.yml");
  ExpectRejected(Replace(good, R"(data: \[ 1751\.783)", "data: [ -1751.783"), "K1", "negative_focal.yml");
  ExpectRejected(Replace(good, R"(data: \[ 1751\.783)", "data: [ .nan"), "K1", "nan_focal.yml");
  ExpectRejected(Replace(good, R"(rows: 3\n   cols: 3\n   dt: d\n   data: \[ 1751\.783, 0\.3731, 641\.047, 0\., 1749\.971, 495\.806, 0\., 0\., 1\. \])",
                         "rows: 2\n   cols: 3\n   dt: d\n   data: [ 1751.783, 0.3731, 641.047, 0., 1749.971, 495.806 ]"),
                 "K1", "k_2x3.yml");
  // Found by fuzz_rig_yaml (Testing/Fuzz/regressions/fuzz_rig_yaml/): rows x cols overflowed int.
  ExpectRejected(Replace(good, R"(rows: 3\n   cols: 3\n   dt: d\n   data: \[ 1751\.783)",
                         "rows: 2147483647\n   cols: 3\n   dt: d\n   data: [ 1751.783"),
                 "K1", "k_huge_rows.yml");
  ExpectRejected(Replace(good, R"(cols: 5\n   dt: d\n   data: \[ -0\.094, 0\.34, -5\.412e-4, -0\.007, -0\.05 \])",
                         "cols: 3\n   dt: d\n   data: [ -0.094, 0.34, -5.412e-4 ]"),
                 "D1", "d_three.yml");
  ExpectRejected(Replace(good, R"(-429\.069894635687)", ".inf"), "T", "infinite_t.yml");
  ExpectRejected(Replace(good, R"(cols: 1\n   dt: d\n   data: \[ -429\.069894635687, 1\.88064225211, 21\.651711642261 \])",
                         "cols: 1\n   dt: d\n   data: [ 0, 0, 0 ]"),
                 "T", "zero_baseline.yml");
  // A reflection: negate the last row of R.
  ExpectRejected(Replace(good, R"(-0\.056220158296, -0\.042952202549, 0\.997494061184)",
                         "0.056220158296, 0.042952202549, -0.997494061184"),
                 "R", "reflection.yml");
  ExpectRejected(good + "rms_reprojection: -1\n", "rms_reprojection", "negative_rms.yml");
  ExpectRejected("this is not: [yaml\n", "", "garbage.yml");
  ExpectRejected("{\"image_width\": 10,", "", "truncated.json");
  EXPECT_THROW(LoadRig(TempPath("does_not_exist.yml")), RigFileError);
}

TEST(StereoRig, EssentialMatrixVanishesOnCorrespondences) {
  const StereoRig rig = PaperRig();
  const Eigen::Vector3d p(150, -40, 1600);
  const Eigen::Vector3d q = rig.right_from_left * p;
  const double residual = (q / q.z()).dot(rig.essential() * (p / p.z()));
  EXPECT_LT(std::abs(residual), 1e-12);
}

}  // namespace
}  // namespace nir
