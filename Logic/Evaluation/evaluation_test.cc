// The CI-size evaluation: a reduced run of the paper's experiments through the whole chain (rendered
// images, detection, recognition, pose), with bounds asserted against the renderer's exact truth, plus
// the small pieces (statistics, ticks, placements, replayed poses, report files).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "Evaluation/chart.h"
#include "Evaluation/error_statistics.h"
#include "Evaluation/evaluation.h"
#include "Evaluation/pose_sampling.h"
#include "Evaluation/pose_sequence_motion.h"

namespace nir {
namespace {

namespace fs = std::filesystem;

TEST(ErrorStatistics, HandComputedValues) {
  const ErrorStatistics s = ComputeErrorStatistics({0.3, -0.4, 0.0, 0.1});
  EXPECT_EQ(s.count, 4);
  EXPECT_NEAR(s.rmse, std::sqrt((0.09 + 0.16 + 0.01) / 4), 1e-12);
  EXPECT_NEAR(s.mae, 0.8 / 4, 1e-12);
  EXPECT_NEAR(s.max_abs, 0.4, 1e-12);
  EXPECT_NEAR(s.mean, 0.0, 1e-12);
  EXPECT_EQ(ComputeErrorStatistics({}).count, 0);
  // Population RMS about the mean of {1, 3}: 1.
  EXPECT_NEAR(RmsAboutMean({1.0, 3.0}), 1.0, 1e-12);
}

TEST(Chart, NiceTicksAreRoundAndCover) {
  const std::vector<double> ticks = NiceTicks(0.0, 0.137, 6);
  ASSERT_GE(ticks.size(), 4u);
  EXPECT_NEAR(ticks[1] - ticks[0], 0.02, 1e-12);
  EXPECT_LE(ticks.front(), 1e-12);
  EXPECT_GE(ticks.back(), 0.12);
  const std::vector<double> wide = NiceTicks(-3.3, 7.9, 6);
  EXPECT_NEAR(wide[1] - wide[0], 2.0, 1e-12);
}

TEST(Chart, RendersAxesAndSeries) {
  Chart chart;
  chart.title = "t";
  chart.x_label = "x";
  chart.y_label = "y";
  ChartSeries s{"line", SeriesColor(0), ChartSeries::Kind::kLine};
  s.x = {0, 1, 2};
  s.y = {0, 1, 0};
  chart.series.push_back(s);
  const cv::Mat image = RenderChart(chart);
  ASSERT_EQ(image.size(), chart.size);
  // The series colour appears (drawn), and not everywhere (the rest is white background).
  int coloured = 0;
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
      coloured += std::abs(p[0] - 180) < 30 && std::abs(p[1] - 119) < 30 && std::abs(p[2] - 31) < 30;
    }
  EXPECT_GT(coloured, 200);
  EXPECT_LT(coloured, image.rows * image.cols / 10);
}

TEST(PoseSequenceMotion, ReplaysAndRefusesBeyondTheList) {
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity(), b = Eigen::Isometry3d::Identity();
  b.translation() = Eigen::Vector3d(1, 2, 3);
  const PoseSequenceMotion motion({a, b});
  EXPECT_TRUE(motion.PoseAt(1, 0.0, 0).isApprox(b));
  EXPECT_THROW(motion.PoseAt(2, 0.0, 0), std::out_of_range);
}

TEST(PoseSampling, PlacementsRespectTheLimits) {
  const StereoRig rig = PaperRig();
  const ToolDefinition tool = PaperTool('A');
  PlacementLimits limits;
  std::uint64_t rng = 5;
  for (int i = 0; i < 50; ++i) {
    const auto pose = SampleToolPlacement(rig, tool, limits, rng);
    ASSERT_TRUE(pose);
    const Eigen::Vector3d centroid = *pose * MarkerCentroid(tool);
    const double distance = (centroid - RigCentre(rig)).norm();
    EXPECT_GE(distance, limits.min_distance_mm - 1e-9);
    EXPECT_LE(distance, limits.max_distance_mm + 1e-9);
    const Eigen::Vector3d normal = pose->linear() * *tool.facing;
    const double angle = std::acos(normal.dot((RigCentre(rig) - centroid).normalized())) * 180 / M_PI;
    EXPECT_LE(angle, limits.max_facing_angle_deg + 1e-6);
    EXPECT_TRUE(ToolAndTipInBothImages(rig, tool, *pose, limits.margin_px));
  }
  // Far behind the cameras: not in the images.
  EXPECT_FALSE(ToolAndTipInBothImages(rig, tool, AbsentPose(), 0.0));
}

// One reduced evaluation shared by the tests below.
class ReducedEvaluation : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    EvaluationOptions options;
    options.quick = true;
    options.seed = 3;
    report_ = new EvaluationReport(RunEvaluation(options));
    folder_ = new std::string((fs::path(NIR_TEST_TMP_DIR) / "evaluation" / "quick").string());
    fs::remove_all(*folder_);
    files_ = new std::vector<std::string>(WriteReport(*report_, *folder_, "evaluation_test"));
  }
  static void TearDownTestSuite() {
    delete report_;
    delete folder_;
    delete files_;
  }
  static EvaluationReport* report_;
  static std::string* folder_;
  static std::vector<std::string>* files_;
};
EvaluationReport* ReducedEvaluation::report_ = nullptr;
std::string* ReducedEvaluation::folder_ = nullptr;
std::vector<std::string>* ReducedEvaluation::files_ = nullptr;

TEST_F(ReducedEvaluation, CalibratedRigIsCloseToTheTruth) {
  const CalibratedRig& c = report_->calibration;
  EXPECT_GE(c.calibration.views_used, 8);
  EXPECT_LT(c.calibration.rms_stereo_px, 0.3);
  EXPECT_LT(std::abs(c.baseline_error_mm), 1.5);
  EXPECT_LT(c.rotation_error_deg, 0.1);
  EXPECT_LT(c.focal_error_left_px, 5.0);
}

TEST_F(ReducedEvaluation, DefaultPipelineRecognizesWithoutWrongPoses) {
  ASSERT_EQ(report_->recognition.size(), 2u);
  for (const auto& r : report_->recognition) {
    for (std::size_t a = 0; a < r.arms.size(); ++a) {
      const RecognitionCounts& c = r.counts[a];
      EXPECT_GT(c.tool_frames_visible, r.frames) << r.arms[a];  // most of the 2 tools x frames
      EXPECT_LE(c.found + c.missed, c.tool_frames_visible) << r.arms[a];
      EXPECT_EQ(c.wrong, c.wrong_identity + c.wrong_tip) << r.arms[a];
      if (r.arms[a].rfind("default", 0) == 0) {
        EXPECT_EQ(c.wrong, 0) << r.arms[a] << ", " << r.loose_spheres << " loose";
        EXPECT_GE(c.rate(), 0.95) << r.arms[a] << ", " << r.loose_spheres << " loose";
      }
    }
  }
}

TEST_F(ReducedEvaluation, StabilityIsSubMillimetreAndDefaultBeatsPlainCentroid) {
  ASSERT_TRUE(report_->stability);
  for (const auto& arm : report_->stability->arms) {
    const bool paper = arm.key.rfind("paper", 0) == 0;
    // The paper's pipeline loses the tool in some placements (its recognizer); the others never do.
    if (paper) EXPECT_GT(arm.frames_tracked, arm.frames_total / 3) << arm.key;
    else EXPECT_EQ(arm.frames_tracked, arm.frames_total) << arm.key;
    for (int axis = 0; axis < 3; ++axis) {
      EXPECT_GT(arm.rms_mm[axis], 0.0) << arm.key;  // fresh noise every frame: the tip does move
      // The paper's pixel-level edges and 3-marker frame (eq. 18-21) jitter far more.
      EXPECT_LT(arm.rms_mm[axis], paper ? 1.0 : 0.1) << arm.key << " axis " << axis;
    }
  }
  const StabilityArm* def = nullptr;
  const StabilityArm* centroid = nullptr;
  for (const auto& arm : report_->stability->arms) {
    if (arm.key == "default_calibrated") def = &arm;
    if (arm.key == "centroid_calibrated") centroid = &arm;
  }
  ASSERT_TRUE(def && centroid);
  EXPECT_LT(def->rms_mm.norm(), centroid->rms_mm.norm());
  // Depth is the worst-determined axis of a stereo rig (paper: Z 0.128 vs X 0.040 mm).
  EXPECT_GT(def->rms_mm.z(), def->rms_mm.x());
}

TEST_F(ReducedEvaluation, StaticMovesMeasuredToATenthOfAMillimetre) {
  ASSERT_TRUE(report_->static_accuracy);
  for (const auto& arm : report_->static_accuracy->arms) {
    if (arm.key.rfind("default", 0) != 0) continue;
    EXPECT_EQ(arm.moves_missing, 0) << arm.key;
    EXPECT_EQ(arm.overall.count, 6 * 4) << arm.key;
    EXPECT_LT(arm.overall.rmse, 0.15) << arm.key;
  }
}

TEST_F(ReducedEvaluation, MarkerDistancesAccurate) {
  ASSERT_TRUE(report_->dynamic);
  EXPECT_NEAR(report_->dynamic->true_mm[0], 70.71, 0.01);
  EXPECT_NEAR(report_->dynamic->true_mm[2], 100.0, 0.01);
  for (const auto& arm : report_->dynamic->arms) {
    for (int d = 0; d < 3; ++d) {
      EXPECT_GT(arm.per_distance[d].count, 0) << arm.key;
      EXPECT_LT(arm.per_distance[d].rmse, arm.key.rfind("default", 0) == 0 ? 0.2 : 2.0) << arm.key << " " << d;
      EXPECT_GE(arm.per_distance[d].max_abs, arm.per_distance[d].rmse) << arm.key;
    }
  }
}

TEST_F(ReducedEvaluation, WritesReportJsonMarkdownAndReadablePlots) {
  std::ifstream json_file(fs::path(*folder_) / "report.json");
  ASSERT_TRUE(json_file);
  const nlohmann::json j = nlohmann::json::parse(json_file);
  for (const char* key : {"calibration", "recognition", "stability", "static_accuracy", "dynamic_accuracy"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_NEAR(j["stability"]["paper_rms_mm"][2].get<double>(), 0.128, 1e-12);
  std::ifstream md_file(fs::path(*folder_) / "report.md");
  const std::string md((std::istreambuf_iterator<char>(md_file)), std::istreambuf_iterator<char>());
  EXPECT_NE(md.find("0.618"), std::string::npos);  // the paper's D16 RMSE beside ours
  EXPECT_NE(md.find("Targets"), std::string::npos);
  for (const char* png : {"recognition.png", "stability_jitter.png", "static_accuracy.png",
                          "dynamic_error_vs_distance.png", "dynamic_error_histogram.png"}) {
    const cv::Mat image = cv::imread((fs::path(*folder_) / png).string());
    EXPECT_FALSE(image.empty()) << png;
    EXPECT_GE(image.cols, 800) << png;
  }
}

}  // namespace
}  // namespace nir
