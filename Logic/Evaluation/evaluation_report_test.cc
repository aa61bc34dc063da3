// Byte-identity guard of the evaluation report: fixed, hand-made experiment results (every section,
// every target row, every chart kind the report draws) written by WriteReport must give exactly the
// files recorded in testdata/: report.md as testdata/evaluation_report.md, and report.json and the
// decoded pixels of every PNG as fingerprints in testdata/evaluation_report_files.golden (pixels
// rather than PNG bytes, which also depend on zlib's version). They were recorded from the report code
// before ReportMarkdown and RenderChart were split into steps, with
//   NIR_WRITE_GOLDEN=1 nir_evaluation_tests --gtest_filter=EvaluationReportFiles.*
// Any changed character or pixel fails the test; record again only for an intended change.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "Evaluation/evaluation.h"
#include "Geometry/stereo_rig.h"
#include "Testing/golden_file.h"

namespace nir {
namespace {

namespace fs = std::filesystem;

ErrorStatistics FixedStatistics(int count, double rmse) { return {count, rmse, 0.8 * rmse, 2.5 * rmse, -0.1 * rmse}; }

std::vector<RecognitionResult> FixedRecognition() {
  std::vector<RecognitionResult> results;
  for (int loose : {0, 4}) {
    RecognitionResult r;
    r.frames = 50;
    r.loose_spheres = loose;
    r.arms = {"default_true", "default_calibrated", "paper_calibrated"};
    r.arm_labels = {"default / true rig", "default / calibrated rig", "paper / calibrated rig"};
    for (int a = 0; a < 3; ++a) {
      RecognitionCounts k;
      k.tool_frames_visible = 98;
      k.tool_frames_all_markers = 90 - loose;
      k.found = 98 - a * 3 - loose / 2;
      k.found_all_markers = 88 - a - loose;
      k.missed = k.tool_frames_visible - k.found;
      k.wrong_identity = a == 2 ? 1 : 0;
      k.wrong_tip = a == 2 ? loose / 2 : 0;
      k.wrong = k.wrong_identity + k.wrong_tip;
      k.max_found_tip_error_mm = 0.123 + 0.2 * a;
      if (a > 0) k.registration_rotation_deg = 0.0123 * a, k.registration_translation_mm = 0.45 * a;
      r.counts.push_back(k);
    }
    results.push_back(r);
  }
  return results;
}

StabilityResult FixedStability() {
  StabilityResult r;
  r.positions = 2;
  r.frames_per_position = 10;
  const char* keys[3] = {"default_calibrated", "paper_calibrated", "centroid_calibrated"};
  const char* labels[3] = {"default / calibrated rig", "paper / calibrated rig", "centroid / calibrated rig"};
  const double scale[3] = {1.0, 8.0, 1.6};
  for (int a = 0; a < 3; ++a) {
    StabilityArm arm;
    arm.key = keys[a];
    arm.label = labels[a];
    for (int p = 0; p < 2; ++p) {
      StabilityPosition position;
      position.distance_mm = 1250.0 + 400.0 * p;
      position.frames_tracked = 10 - a;
      position.rms_mm = scale[a] * Eigen::Vector3d(0.011 + 0.002 * p, 0.009 + 0.001 * p, 0.041 + 0.01 * p);
      arm.positions.push_back(position);
    }
    arm.rms_mm = scale[a] * Eigen::Vector3d(0.012, 0.0095, 0.046);
    arm.frames_total = 20;
    arm.frames_tracked = 20 - 2 * a;
    r.arms.push_back(arm);
  }
  return r;
}

StaticResult FixedStatic() {
  StaticResult r;
  r.positions = PaperStaticPositions();
  r.trials_per_position = 1;
  const char* keys[4] = {"default_true", "default_calibrated", "paper_true", "paper_calibrated"};
  const char* labels[4] = {"default / true rig", "default / calibrated rig", "paper / true rig",
                           "paper / calibrated rig"};
  for (int a = 0; a < 4; ++a) {
    StaticArm arm;
    arm.key = keys[a];
    arm.label = labels[a];
    arm.steps_mm = {5, 10, 15, 20};
    for (int s = 0; s < 4; ++s) arm.per_step.push_back(FixedStatistics(a == 3 && s == 2 ? 0 : 6, 0.03 * (a + 1) + 0.01 * s));
    for (std::size_t p = 0; p < r.positions.size(); ++p) {
      arm.per_position.push_back(FixedStatistics(a == 2 && p == 5 ? 0 : 4, 0.02 * (a + 1) + 0.005 * p));
      arm.per_position_step.emplace_back();
      for (int s = 0; s < 4; ++s) arm.per_position_step.back().push_back(FixedStatistics(1, 0.01 * (a + p + s + 1)));
    }
    arm.overall = FixedStatistics(24, 0.035 * (a + 1));
    arm.moves_missing = a >= 2 ? a : 0;
    r.arms.push_back(arm);
  }
  return r;
}

DynamicResult FixedDynamic() {
  DynamicResult r;
  r.poses = 12;
  r.true_mm[0] = 70.7107, r.true_mm[1] = 50.0, r.true_mm[2] = 100.0;
  for (const char* pipeline : {"default", "paper"}) {
    const bool paper = std::string(pipeline) == "paper";
    DynamicArm arm;
    arm.key = std::string(pipeline) + "_calibrated";
    arm.label = std::string(pipeline) + " / calibrated rig";
    for (int i = 0; i < r.poses; ++i) {
      DynamicSample sample;
      sample.distance_mm = 1200.0 + 50.0 * i;
      for (int d = 0; d < 3; ++d)
        if (!(paper && i % 5 == d)) sample.error_mm[d] = (paper ? 4.0 : 1.0) * 0.01 * ((i * 7 + d * 3) % 11 - 5);
      arm.samples.push_back(sample);
    }
    for (int d = 0; d < 3; ++d) arm.per_distance[d] = FixedStatistics(paper ? 10 : 12, (paper ? 0.2 : 0.04) + 0.01 * d);
    arm.poses_tracked = paper ? 10 : 12;
    r.arms.push_back(arm);
  }
  return r;
}

EvaluationReport FixedReport() {
  EvaluationReport report;
  report.options.quick = true;
  report.options.seed = 5;
  report.sizes.calibration_views = 12;
  report.setup.true_rig = PaperRig();
  report.setup.calibrated_rig = PaperRig();
  CalibratedRig& c = report.calibration;
  c.calibration.rig = PaperRig();
  c.calibration.views_given = 12;
  c.calibration.views_used = 11;
  c.calibration.rms_left_px = 0.081, c.calibration.rms_right_px = 0.093, c.calibration.rms_stereo_px = 0.11;
  c.calibration.epipolar_rms_px = 0.052;
  c.seconds = 3.25;
  c.focal_error_left_px = 0.71, c.focal_error_right_px = 1.07;
  c.baseline_error_mm = -0.231, c.rotation_error_deg = 0.0042;
  report.recognition = FixedRecognition();
  report.stability = FixedStability();
  report.static_accuracy = FixedStatic();
  report.dynamic = FixedDynamic();
  report.seconds = 42.4;
  report.seconds_per_experiment = {{"recognition", 10.25}, {"stability", 8.5}, {"static", 6.0}, {"dynamic", 4.75}};
  return report;
}

std::string BytesFingerprint(const std::string& bytes) {
  return ImageFingerprint(cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data())));
}

TEST(EvaluationReportFiles, FixedResultsWriteAsRecorded) {
  const std::string folder = (fs::path(NIR_TEST_TMP_DIR) / "evaluation" / "golden").string();
  fs::remove_all(folder);
  const std::vector<std::string> written = WriteReport(FixedReport(), folder, "nirtrack eval --quick --seed 5");
  ASSERT_EQ(written.size(), 7u);
  ExpectMatchesGolden(std::string(NIR_TEST_GOLDEN_DIR) + "/evaluation_report.md",
                      ReadWholeFile((fs::path(folder) / "report.md").string()));
  std::string fingerprints = "report.json " + BytesFingerprint(ReadWholeFile((fs::path(folder) / "report.json").string())) + "\n";
  for (const char* png : {"recognition.png", "stability_jitter.png", "static_accuracy.png",
                          "dynamic_error_vs_distance.png", "dynamic_error_histogram.png"}) {
    const cv::Mat image = cv::imread((fs::path(folder) / png).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(image.empty()) << png;
    fingerprints += std::string(png) + " " + ImageFingerprint(image) + "\n";
  }
  ExpectMatchesGolden(std::string(NIR_TEST_GOLDEN_DIR) + "/evaluation_report_files.golden", fingerprints);
}

}  // namespace
}  // namespace nir
