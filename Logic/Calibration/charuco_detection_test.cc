// ChArUco targets (ArUco markers: Garrido-Jurado et al., Pattern Recognition 2014; board layout and
// detection: OpenCV 4.6 contrib aruco, OpenCV's ChArUco tutorial) against independent truth: the spec
// parser and OpenCV's own board geometry; corners detected in rendered images against
// CameraModel::Project of the true corners (the renderer casts rays backwards through the lens), with
// the whole board in view and with part of it outside the image.
#include <gtest/gtest.h>

#include <algorithm>

#include "Calibration/calibration_target.h"
#include "Calibration/charuco_detection.h"
#include "Simulation/simulated_target.h"
#include "Geometry/stereo_rig.h"
#include "Simulation/checkerboard_sequence.h"

namespace nir {
namespace {

constexpr const char* kBoardSpec = "charuco:10x7:50:30";  // the size of checkerboard:9x6:50, 54 corners

std::string ParseError(const std::string& spec) {
  try {
    ParseCalibrationTarget(spec);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(CharucoTarget, ParsesSpecs) {
  const CalibrationTarget target = ParseCalibrationTarget("charuco:10x7:50:30");
  EXPECT_TRUE(target.is_charuco());
  EXPECT_EQ(target.squares_x(), 10);
  EXPECT_EQ(target.squares_y(), 7);
  EXPECT_EQ(target.inner_cols, 9);
  EXPECT_EQ(target.inner_rows, 6);
  EXPECT_DOUBLE_EQ(target.square_mm, 50.0);
  EXPECT_DOUBLE_EQ(target.marker_mm, 30.0);
  EXPECT_EQ(target.dictionary, "DICT_4X4_50");
  EXPECT_EQ(target.ToString(), "charuco:10x7:50:30:DICT_4X4_50");
  EXPECT_EQ(ParseCalibrationTarget(target.ToString()).ToString(), target.ToString());
  const CalibrationTarget other = ParseCalibrationTarget("charuco:5x7:22.5:17.25:DICT_6X6_250");
  EXPECT_EQ(other.dictionary, "DICT_6X6_250");
  EXPECT_EQ(other.dictionary_id, cv::aruco::DICT_6X6_250);
  EXPECT_DOUBLE_EQ(other.marker_mm, 17.25);
  EXPECT_EQ(ParseCalibrationTarget("charuco:12x9:40:30:DICT_APRILTAG_36h11").dictionary_id,
            cv::aruco::DICT_APRILTAG_36h11);
  // The checkerboard form is unchanged.
  EXPECT_FALSE(ParseCalibrationTarget("checkerboard:9x6:40").is_charuco());

  // Object points are OpenCV's: ids row by row from the board's outer corner, one square in.
  for (const char* spec : {"charuco:10x7:50:30", "charuco:5x7:22.5:17.25:DICT_6X6_250"}) {
    const CalibrationTarget t = ParseCalibrationTarget(spec);
    const auto board = MakeCharucoBoard(t);
    const auto points = t.ObjectPoints();
    ASSERT_EQ(points.size(), board->chessboardCorners.size()) << spec;
    for (std::size_t i = 0; i < points.size(); ++i) {
      EXPECT_NEAR(points[i].x, board->chessboardCorners[i].x, 1e-4) << spec << " " << i;
      EXPECT_NEAR(points[i].y, board->chessboardCorners[i].y, 1e-4) << spec << " " << i;
      EXPECT_EQ(points[i].z, 0.f);
    }
  }
}

TEST(CharucoTarget, RefusesMalformedSpecsNamingTheProblem) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"charuco:10x7:50", "SQUARESXxSQUARESY:SQUARE_MM:MARKER_MM"},   // no marker size
      {"charuco:10x7", "SQUARESXxSQUARESY"},
      {"charuco:10*7:50:30", "SQUARESXxSQUARESY"},
      {"charuco:10x7:50:30:", "SQUARESXxSQUARESY"},
      {"charuco:10x7:50mm:30", "SQUARESXxSQUARESY"},
      {"charuco:2x7:50:30", "squares per side must be 3..100"},
      {"charuco:10x101:50:30", "squares per side must be 3..100"},
      {"charuco:10x7:0:0", "square size must be positive"},
      {"charuco:10x7:50:0", "marker size must be positive and smaller"},
      {"charuco:10x7:50:50", "marker size must be positive and smaller"},
      {"charuco:10x7:50:60", "marker size must be positive and smaller"},
      {"charuco:10x7:50:30:DICT_4X4_51", "unknown dictionary 'DICT_4X4_51'"},
      {"charuco:10x7:50:30:dict_4x4_50", "unknown dictionary"},
      {"charuco:12x9:50:30", "needs 54 markers but DICT_4X4_50 has only 50"},
      {"charuco:10x7:50:30:DICT_APRILTAG_16h5", "needs 35 markers but DICT_APRILTAG_16h5 has only 30"},
      {"aruco:10x7:50:30", "charuco:SQUARESXxSQUARESY"},
      {"", "checkerboard:COLSxROWS"},
  };
  for (const auto& [spec, expected] : cases) {
    const std::string message = ParseError(spec);
    EXPECT_NE(message.find(expected), std::string::npos) << spec << ": '" << message << "'";
    EXPECT_NE(message.find("--board '" + spec + "'"), std::string::npos) << message;
  }
  // The unknown-dictionary message lists OpenCV's names.
  EXPECT_NE(ParseError("charuco:10x7:50:30:DICT_X").find("DICT_APRILTAG_36h11"), std::string::npos);
}

double CornerError(const DetectedCorners& found,
                   const std::vector<std::optional<Eigen::Vector2d>>& truth, double* worst) {
  double sum_squares = 0.0;
  for (std::size_t k = 0; k < found.ids.size(); ++k) {
    const auto& t = truth[found.ids[k]];
    if (!t) return 1e9;  // a corner where the lens puts none
    const double e = (Eigen::Vector2d(found.points[k].x, found.points[k].y) - *t).norm();
    sum_squares += e * e;
    *worst = std::max(*worst, e);
  }
  return std::sqrt(sum_squares / std::max<std::size_t>(found.ids.size(), 1));
}

TEST(CharucoDetection, CornersFoundWhereTheLensProjectsThem) {
  // Rendered views with the sensor's noise, both cameras of the paper rig (the right lens has
  // k3 = -10.3). Measured: 0.030-0.076 px RMS per image and 0.19 px at worst over 40 images of this
  // board, as the checkerboard detector on the same poses (0.030-0.070 px, worst 0.14 px); OpenCV
  // 4.6's own interpolated corners are off by (+0.5, +0.5) px.
  const StereoRig rig = PaperRig();
  const CalibrationTarget target = ParseCalibrationTarget(kBoardSpec);
  BoardSequenceOptions options;
  options.board = SimulatedBoardFor(target);
  options.views = 4;
  options.seed = 5;
  const auto poses = SampleBoardPoses(rig, options);
  const BoardSequenceRenderer renderer(rig, options);
  const CharucoDetector detector(target);
  double sum_squares = 0.0, worst = 0.0;
  int count = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const StereoFrame frame = renderer.Render(poses[i], static_cast<int>(i));
    for (int side = 0; side < 2; ++side) {
      const DetectedCorners found = detector.Detect(side == 0 ? frame.left : frame.right);
      EXPECT_EQ(found.ids.size(), 54u) << i << " " << side;
      EXPECT_TRUE(std::is_sorted(found.ids.begin(), found.ids.end()));
      const auto truth =
          side == 0 ? ProjectBoardCorners(rig.left, options.board, poses[i])
                    : ProjectBoardCorners(rig.right, options.board, rig.right_from_left * poses[i]);
      const double rms = CornerError(found, truth, &worst);
      EXPECT_LT(rms, 0.1) << "view " << i << " side " << side;
      sum_squares += rms * rms * found.ids.size();
      count += static_cast<int>(found.ids.size());
    }
  }
  const double rms = std::sqrt(sum_squares / count);
  EXPECT_LT(rms, 0.08);
  EXPECT_LT(worst, 0.3);
  RecordProperty("corner_rms_px", std::to_string(rms));
  RecordProperty("corner_worst_px", std::to_string(worst));
}

TEST(CharucoDetection, PartlyVisibleBoardYieldsTheCornersInView) {
  // The board hangs over the left image's border: the corners in view come with their ids, in place.
  const StereoRig rig = PaperRig();
  const CameraModel& camera = rig.left;
  const CalibrationTarget target = ParseCalibrationTarget(kBoardSpec);
  const PlanarBoard board = SimulatedBoardFor(target);
  Eigen::Isometry3d camera_from_board = Eigen::Isometry3d::Identity();
  camera_from_board.linear() =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(0, 1, 0)).toRotationMatrix();
  // The centre of the corners, (250, 175) mm, placed 450 mm left of the optical axis at 1.4 m, where
  // the image ends 513 mm left of it: a quarter of the board is outside the image.
  camera_from_board.translation() =
      Eigen::Vector3d(-450.0, -30.0, 1400.0) - camera_from_board.linear() * Eigen::Vector3d(250, 175, 0);
  const auto truth = ProjectBoardCorners(camera, board, camera_from_board);
  const int in_view = static_cast<int>(std::count_if(truth.begin(), truth.end(),
                                                     [](const auto& p) { return p.has_value(); }));
  ASSERT_GT(in_view, 12);
  ASSERT_LT(in_view, 45);
  const CheckerboardRenderer renderer(camera);
  const BoardSequenceOptions defaults;
  SensorModel sensor(defaults.sensor, camera.width(), camera.height());
  const cv::Mat image =
      sensor.ExposeFull(renderer.RenderSignal(board, camera_from_board, defaults.exposure), 7);
  const DetectedCorners found = CharucoDetector(target).Detect(image);
  // Corners next to the border need both their markers whole in the image: most, not all, of those
  // in view are found, and none that is not.
  EXPECT_GE(static_cast<int>(found.ids.size()), in_view - 12);
  EXPECT_LE(static_cast<int>(found.ids.size()), in_view);
  double worst = 0.0;
  EXPECT_LT(CornerError(found, truth, &worst), 0.1);
  EXPECT_LT(worst, 0.3);
  RecordProperty("corners_in_view", in_view);
  RecordProperty("corners_found", static_cast<int>(found.ids.size()));
}

}  // namespace
}  // namespace nir
