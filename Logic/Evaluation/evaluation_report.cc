// The evaluation report: JSON, Markdown tables and the PNG charts (see evaluation.h).
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>

#include "Evaluation/chart.h"
#include "Evaluation/evaluation.h"
#include "Simulation/sensor_model.h"
#include "Simulation/sphere_renderer.h"

namespace nir {
namespace {

namespace fs = std::filesystem;

const char* kDistanceNames[3] = {"D16", "D14", "D24"};
constexpr double kPaperStabilityMm[3] = {0.040, 0.025, 0.128};
constexpr double kPaperStaticRmseMm[4] = {0.62, 0.93, 1.22, 1.18};
constexpr double kPaperDynamicRmseMm[3] = {0.618, 0.521, 0.577};
constexpr double kPaperDynamicMaeMm[3] = {0.525, 0.410, 0.462};
constexpr double kPaperDynamicMaxColumnMm[3] = {0.407, 0.172, 1.065};
// Targets for the default pipeline with the calibrated rig.
constexpr double kTargetRecognition = 0.999;
constexpr double kTargetStaticRmseMm = 0.1;
constexpr double kTargetDynamicRmseMm = 0.15;

std::string Pass(bool ok) { return ok ? "**met**" : "**not met**"; }
std::string Mm(double v) { return fmt::format("{:.3f}", v); }

nlohmann::json RigJson(const StereoRig& rig) {
  auto camera = [](const CameraModel& c) {
    return nlohmann::json{{"fx", c.fx()}, {"fy", c.fy()}, {"cx", c.camera_matrix()(0, 2)},
                          {"cy", c.camera_matrix()(1, 2)},
                          {"distortion", std::vector<double>(c.distortion().begin(), c.distortion().begin() + 5)}};
  };
  const Eigen::Vector3d t = rig.right_from_left.translation();
  return {{"left", camera(rig.left)}, {"right", camera(rig.right)}, {"T_mm", {t.x(), t.y(), t.z()}},
          {"baseline_mm", rig.baseline_mm()}};
}

const StabilityArm* FindArm(const StabilityResult& r, const std::string& key) {
  for (const auto& a : r.arms)
    if (a.key == key) return &a;
  return nullptr;
}
template <typename Arm>
const Arm* FindArmIn(const std::vector<Arm>& arms, const std::string& key) {
  for (const auto& a : arms)
    if (a.key == key) return &a;
  return nullptr;
}

// ---- charts ----
std::vector<Chart> StabilityCharts(const StabilityResult& r) {
  std::vector<Chart> charts;
  const char* axes[3] = {"X", "Y", "Z"};
  const std::vector<std::string> keys = {"default_calibrated", "paper_calibrated", "centroid_calibrated"};
  const std::vector<std::string> names = {"default pipeline", "paper pipeline", "plain centroid"};
  for (int axis = 0; axis < 3; ++axis) {
    Chart chart;
    chart.title = fmt::format("Tip jitter along {} per position (RMS over {} frames, calibrated rig)", axes[axis],
                              r.frames_per_position);
    chart.x_label = "position (tip distance from the rig centre)";
    chart.y_label = fmt::format("RMS {} (mm)", axes[axis]);
    chart.size = cv::Size(1000, 330);
    const StabilityArm* first = FindArm(r, keys[0]);
    if (first)
      for (const auto& p : first->positions) chart.x_categories.push_back(fmt::format("{:.2f} m", p.distance_mm / 1000));
    const double width = 0.8 / keys.size();
    double top = kPaperStabilityMm[axis];
    for (std::size_t k = 0; k < keys.size(); ++k) {
      const StabilityArm* arm = FindArm(r, keys[k]);
      if (!arm) continue;
      ChartSeries s{names[k], SeriesColor(static_cast<int>(k)), ChartSeries::Kind::kBars};
      s.bar_width = width * 0.95;
      for (std::size_t p = 0; p < arm->positions.size(); ++p) {
        s.x.push_back(p - 0.4 + width * (k + 0.5));
        s.y.push_back(arm->positions[p].rms_mm[axis]);
        top = std::max(top, arm->positions[p].rms_mm[axis]);
      }
      chart.series.push_back(s);
    }
    ChartSeries paper{fmt::format("paper, all positions: {:.3f} mm", kPaperStabilityMm[axis]), cv::Scalar(0, 0, 0),
                      ChartSeries::Kind::kHorizontalLine};
    paper.y = {kPaperStabilityMm[axis]};
    paper.dashed = true;
    chart.series.push_back(paper);
    chart.y_range = std::make_pair(0.0, top * 2.0);
    charts.push_back(chart);
  }
  return charts;
}

std::vector<Chart> DynamicScatterCharts(const DynamicResult& r) {
  std::vector<Chart> charts;
  for (const std::string pipeline : {"default", "paper"}) {
    const DynamicArm* arm = FindArmIn(r.arms, pipeline + "_calibrated");
    if (!arm) continue;
    Chart chart;
    chart.title = fmt::format("Marker distance errors against distance: {} pipeline, calibrated rig", pipeline);
    chart.x_label = "tool distance from the rig centre (m)";
    chart.y_label = "measured - true (mm)";
    chart.size = cv::Size(1000, 420);
    double extent = 0.05;
    for (int d = 0; d < 3; ++d) {
      ChartSeries s{kDistanceNames[d], SeriesColor(d), ChartSeries::Kind::kPoints};
      for (const auto& sample : arm->samples) {
        if (!sample.error_mm[d]) continue;
        s.x.push_back(sample.distance_mm / 1000.0);
        s.y.push_back(*sample.error_mm[d]);
        extent = std::max(extent, std::abs(*sample.error_mm[d]));
      }
      chart.series.push_back(s);
    }
    chart.y_range = std::make_pair(-extent * 1.15, extent * 1.6);
    charts.push_back(chart);
  }
  return charts;
}

std::vector<Chart> DynamicHistogramCharts(const DynamicResult& r) {
  std::vector<Chart> charts;
  for (const std::string pipeline : {"default", "paper"}) {
    const DynamicArm* arm = FindArmIn(r.arms, pipeline + "_calibrated");
    if (!arm) continue;
    double extent = 0.02;
    for (const auto& sample : arm->samples)
      for (int d = 0; d < 3; ++d)
        if (sample.error_mm[d]) extent = std::max(extent, std::abs(*sample.error_mm[d]));
    const std::vector<double> ticks = NiceTicks(-extent, extent, 8);
    const double lo = ticks.front() > -extent ? ticks.front() - (ticks[1] - ticks[0]) : ticks.front();
    const double hi = ticks.back() < extent ? ticks.back() + (ticks[1] - ticks[0]) : ticks.back();
    const int bins = 24;
    Chart chart;
    chart.title = fmt::format("Histogram of marker distance errors: {} pipeline, calibrated rig ({} poses)", pipeline,
                              r.poses);
    chart.x_label = "measured - true (mm)";
    chart.y_label = "poses per bin";
    chart.size = cv::Size(1000, 400);
    double top = 1.0;
    for (int d = 0; d < 3; ++d) {
      ChartSeries s{fmt::format("{} (RMSE {:.3f} mm)", kDistanceNames[d], arm->per_distance[d].rmse), SeriesColor(d),
                    ChartSeries::Kind::kStep};
      std::vector<double> counts(bins, 0.0);
      for (const auto& sample : arm->samples) {
        if (!sample.error_mm[d]) continue;
        const int b = std::clamp(static_cast<int>((*sample.error_mm[d] - lo) / (hi - lo) * bins), 0, bins - 1);
        counts[b] += 1.0;
      }
      for (int b = 0; b <= bins; ++b) s.x.push_back(lo + (hi - lo) * b / bins);
      s.y = counts;
      for (double c : counts) top = std::max(top, c);
      chart.series.push_back(s);
    }
    chart.x_range = std::make_pair(lo, hi);
    chart.y_range = std::make_pair(0.0, top * 1.4);
    charts.push_back(chart);
  }
  return charts;
}

std::vector<Chart> StaticCharts(const StaticResult& r) {
  const std::vector<std::string> keys = {"default_true", "default_calibrated", "paper_true", "paper_calibrated"};
  const std::vector<std::string> names = {"default / true rig", "default / calibrated rig", "paper / true rig",
                                          "paper / calibrated rig"};
  std::vector<Chart> charts;
  Chart by_position;
  by_position.title = "Static accuracy: RMSE of the 5-20 mm moves at each position (no bar: no move measured)";
  by_position.x_label = "position (distance along the viewing axis, offset)";
  by_position.y_label = "RMSE of the move (mm)";
  by_position.size = cv::Size(1000, 400);
  for (const auto& p : r.positions) {
    std::string name = fmt::format("{:.1f} m", p.distance_mm / 1000);
    if (p.right_mm != 0) name += fmt::format(" {:+.0f} X", p.right_mm);
    if (p.down_mm != 0) name += fmt::format(" {:+.0f} Y", p.down_mm);
    by_position.x_categories.push_back(name);
  }
  Chart by_step;
  by_step.title = "Static accuracy: RMSE per move length, all positions (paper: Table 5)";
  by_step.x_label = "commanded move (mm)";
  by_step.y_label = "RMSE of the move (mm)";
  by_step.size = cv::Size(1000, 400);
  by_step.x_categories = {"5", "10", "15", "20"};
  const double width = 0.8 / (keys.size() + 1);
  double top1 = 0.0, top2 = 0.0;
  for (std::size_t k = 0; k < keys.size(); ++k) {
    const StaticArm* arm = FindArmIn(r.arms, keys[k]);
    if (!arm) continue;
    ChartSeries s{names[k], SeriesColor(static_cast<int>(k)), ChartSeries::Kind::kBars};
    s.bar_width = width * 0.95;
    for (std::size_t p = 0; p < arm->per_position.size(); ++p) {
      s.x.push_back(p - 0.4 + width * (k + 0.5) + width / 2);
      s.y.push_back(arm->per_position[p].rmse);
      top1 = std::max(top1, arm->per_position[p].rmse);
    }
    by_position.series.push_back(s);
    ChartSeries t = s;
    t.value_labels = true;
    t.x.clear();
    t.y.clear();
    for (std::size_t i = 0; i < arm->per_step.size(); ++i) {
      t.x.push_back(i - 0.4 + width * (k + 0.5));
      t.y.push_back(arm->per_step[i].rmse);
      top2 = std::max(top2, arm->per_step[i].rmse);
    }
    by_step.series.push_back(t);
  }
  ChartSeries paper{"paper (Table 5)", cv::Scalar(60, 60, 60), ChartSeries::Kind::kBars};
  paper.bar_width = width * 0.95;
  paper.value_labels = true;
  for (int i = 0; i < 4; ++i) {
    paper.x.push_back(i - 0.4 + width * (keys.size() + 0.5));
    paper.y.push_back(kPaperStaticRmseMm[i]);
    top2 = std::max(top2, kPaperStaticRmseMm[i]);
  }
  by_step.series.push_back(paper);
  by_position.y_range = std::make_pair(0.0, std::max(0.01, top1) * 1.6);
  by_step.y_range = std::make_pair(0.0, top2 * 1.9);
  charts.push_back(by_position);
  charts.push_back(by_step);
  return charts;
}

Chart RecognitionChart(const std::vector<RecognitionResult>& results) {
  Chart chart;
  chart.title = "Recognition: tool-frames found with the right pose (% of visible)";
  chart.x_label = "condition";
  chart.y_label = "found (%)";
  chart.size = cv::Size(1000, 400);
  for (const auto& r : results) chart.x_categories.push_back(fmt::format("2 tools, {} loose spheres", r.loose_spheres));
  if (results.empty()) return chart;
  const std::size_t arms = results[0].arms.size();
  const double width = 0.8 / (arms + 1);
  double low = 100.0;
  for (std::size_t a = 0; a < arms; ++a) {
    ChartSeries s{results[0].arm_labels[a], SeriesColor(static_cast<int>(a)), ChartSeries::Kind::kBars};
    s.bar_width = width * 0.95;
    s.value_labels = true;
    for (std::size_t c = 0; c < results.size(); ++c) {
      s.x.push_back(c - 0.4 + width * (a + 0.5));
      s.y.push_back(100.0 * results[c].counts[a].rate());
      low = std::min(low, s.y.back());
    }
    chart.series.push_back(s);
  }
  ChartSeries paper{"paper", cv::Scalar(60, 60, 60), ChartSeries::Kind::kBars};
  paper.bar_width = width * 0.95;
  paper.value_labels = true;
  for (std::size_t c = 0; c < results.size(); ++c) {
    paper.x.push_back(c - 0.4 + width * (arms + 0.5));
    paper.y.push_back(results[c].loose_spheres ? 95.0 : 96.0);
    low = std::min(low, paper.y.back());
  }
  chart.series.push_back(paper);
  chart.y_range = std::make_pair(std::max(0.0, std::floor(low / 10.0) * 10.0 - 10.0), 112.0);
  return chart;
}

// ---- report.md, one section each ----
void WriteIntroduction(std::ostream& md, const EvaluationReport& report, const std::string& command_line) {
  md << "# NIRTracker evaluation: the paper's experiments on the simulator\n\n";
  md << "Produced by `" << command_line << "` in " << fmt::format("{:.0f}", report.seconds) << " s"
     << (report.options.quick ? " (**quick run**: few frames, figures are indicative only)" : "") << ".\n\n";
  md << "Every pipeline sees the same rendered frames. *true rig*: the rig the images were rendered with; "
        "*calibrated rig*: the rig obtained by the calibration library (Zhang, as `nirtrack calibrate`) from "
     << report.sizes.calibration_views
     << " rendered checkerboard views. Pipelines: **default** (blob detector, default recognizer, rigid fit "
        "of all markers), **paper** (Canny + ellipse centres, the paper's 2D recognition, closed-form "
        "triangulation eq. 14-17, tool frame eq. 18-21), and for stability the **plain centroid** baseline "
        "(background-subtracted grey-level centroid, default recognizer, rigid fit).\n\n";
}

void WriteSetup(std::ostream& md, const EvaluationReport& report) {
  const StereoCalibrationResult& c = report.calibration.calibration;
  const SensorParameters& s = report.setup.sensor;
  md << "## Setup\n\n";
  md << fmt::format(
      "- Sensor (EMVA 1288 model): full well {:.0f} e-, {} bit, gain {:.1f} e-/DN, read noise {:.1f} e-, "
      "background {:.0f} e-, marker peak {:.0f} % of full well at {:.0f} mm; shot noise {}.\n",
      s.full_well_e, s.bit_depth, s.gain(), s.read_noise_e, s.background_e, 100 * s.marker_peak_fraction,
      s.reference_distance_mm, s.noise ? "on" : "off");
  md << fmt::format("- Render: supersampling {}x{}, PSF sigma {:.2f} px.\n", report.setup.render.supersampling,
                    report.setup.render.supersampling, report.setup.render.psf_sigma_px);
  md << fmt::format(
      "- Calibration: {} of {} views used, reprojection RMS left {:.3f} px, right {:.3f} px, stereo {:.3f} px, "
      "epipolar RMS {:.3f} px; focal length error left {:.2f} px, right {:.2f} px; baseline error {:+.3f} mm; "
      "rotation error {:.4f} deg.\n\n",
      c.views_used, c.views_given, c.rms_left_px, c.rms_right_px, c.rms_stereo_px, c.epipolar_rms_px,
      report.calibration.focal_error_left_px, report.calibration.focal_error_right_px,
      report.calibration.baseline_error_mm, report.calibration.rotation_error_deg);
}

// The stability rows of the targets table: below the plain centroid, and at most the paper's figures.
void WriteStabilityTargets(std::ostream& md, const StabilityResult& stability) {
  const StabilityArm* d = FindArm(stability, "default_calibrated");
  const StabilityArm* b = FindArm(stability, "centroid_calibrated");
  if (!d || !b) return;
  bool below_baseline = true, below_paper = true;
  for (int i = 0; i < 3; ++i) {
    below_baseline = below_baseline && d->rms_mm[i] < b->rms_mm[i];
    below_paper = below_paper && d->rms_mm[i] <= kPaperStabilityMm[i];
  }
  md << fmt::format("| stability RMS X/Y/Z below the plain centroid ({:.3f}/{:.3f}/{:.3f}) | {:.3f}/{:.3f}/{:.3f} mm | {} |\n",
                    b->rms_mm.x(), b->rms_mm.y(), b->rms_mm.z(), d->rms_mm.x(), d->rms_mm.y(), d->rms_mm.z(),
                    Pass(below_baseline));
  md << fmt::format("| stability RMS X/Y/Z <= paper 0.040/0.025/0.128 mm | {:.3f}/{:.3f}/{:.3f} mm | {} |\n",
                    d->rms_mm.x(), d->rms_mm.y(), d->rms_mm.z(), Pass(below_paper));
}

void WriteTargets(std::ostream& md, const EvaluationReport& report) {
  md << "## Targets (default pipeline, calibrated rig, 1.2-1.8 m)\n\n| target | measured | |\n|---|---|---|\n";
  for (const auto& r : report.recognition) {
    for (std::size_t a = 0; a < r.arms.size(); ++a) {
      if (r.arms[a] != "default_calibrated") continue;
      const auto& k = r.counts[a];
      md << fmt::format("| recognition >= 99.9 %, 0 wrong ({} loose) | {:.2f} %, {} wrong | {} |\n", r.loose_spheres,
                        100 * k.rate(), k.wrong, Pass(k.rate() >= kTargetRecognition && k.wrong == 0));
    }
  }
  if (report.stability) WriteStabilityTargets(md, *report.stability);
  if (report.static_accuracy) {
    if (const StaticArm* a = FindArmIn(report.static_accuracy->arms, "default_calibrated"))
      md << fmt::format("| static accuracy RMSE <= 0.1 mm | {:.3f} mm | {} |\n", a->overall.rmse,
                        Pass(a->overall.rmse <= kTargetStaticRmseMm));
  }
  if (report.dynamic) {
    if (const DynamicArm* a = FindArmIn(report.dynamic->arms, "default_calibrated")) {
      bool ok = true;
      for (int d = 0; d < 3; ++d) ok = ok && a->per_distance[d].rmse <= kTargetDynamicRmseMm;
      md << fmt::format("| D16/D14/D24 RMSE <= 0.15 mm | {:.3f}/{:.3f}/{:.3f} mm | {} |\n", a->per_distance[0].rmse,
                        a->per_distance[1].rmse, a->per_distance[2].rmse, Pass(ok));
    }
  }
  md << "\n";
}

void WriteRecognition(std::ostream& md, const std::vector<RecognitionResult>& recognition) {
  md << "## 1. Recognition\n\nTwo of the paper's tools A, B, C per frame (all three configured, so A/B mirror "
        "confusions count), placed at random facing the rig within 50 deg at 1.2-1.8 m. *Found*: visible "
        "tool-frames reported with the right identity and the tip within 2 mm of the truth. *Wrong*: reported "
        "poses of a tool that is absent, or with the tip more than 2 mm off (counted apart, never as found). "
        "With the calibrated rig, tips are compared after one rigid registration of its tracker frame to the true "
        "one per run (its left-camera frame is itself estimated; the registration is listed below).\n\n";
  md << "| condition | pipeline / rig | visible | found | found % | paper | missed | wrong (identity / tip) | "
        "found % with all 6 markers | largest tip error of found (mm) |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : recognition) {
    for (std::size_t a = 0; a < r.arms.size(); ++a) {
      const auto& k = r.counts[a];
      md << fmt::format("| {} frames, {} loose | {} | {} | {} | {:.2f} | {} % | {} | {} ({} / {}) | {:.2f} | {:.3f} |\n", r.frames,
                        r.loose_spheres, r.arm_labels[a], k.tool_frames_visible, k.found, 100 * k.rate(),
                        r.loose_spheres ? 95 : 96, k.missed, k.wrong, k.wrong_identity, k.wrong_tip,
                        k.tool_frames_all_markers ? 100.0 * k.found_all_markers / k.tool_frames_all_markers : 0.0,
                        k.max_found_tip_error_mm);
    }
  }
  md << "\nFrame registration of the calibrated rig (rotation, translation):";
  for (const auto& r : recognition)
    for (std::size_t a = 0; a < r.arms.size(); ++a)
      if (r.counts[a].registration_rotation_deg > 0.0)
        md << fmt::format(" {} with {} loose: {:.4f} deg, {:.2f} mm;", r.arm_labels[a], r.loose_spheres,
                          r.counts[a].registration_rotation_deg, r.counts[a].registration_translation_mm);
  md << "\n\n![recognition](recognition.png)\n\n";
}

void WriteStability(std::ostream& md, const StabilityResult& r) {
  md << fmt::format("## 2. Stability\n\nTool A held still at {} random positions (facing the rig within 30 deg, "
                    "1.2-1.8 m), {} frames each with fresh sensor noise. RMS of the tip about its mean per tracker "
                    "axis (X right, Y down, Z depth), pooled over positions as sqrt(mean variance).\n\n",
                    r.positions, r.frames_per_position);
  md << "| pipeline / rig | RMS X (mm) | RMS Y (mm) | RMS Z (mm) | frames tracked |\n|---|---|---|---|---|\n";
  md << "| paper (published) | 0.040 | 0.025 | 0.128 | |\n";
  for (const auto& a : r.arms)
    md << fmt::format("| {} | {:.4f} | {:.4f} | {:.4f} | {}/{} |\n", a.label, a.rms_mm.x(), a.rms_mm.y(),
                      a.rms_mm.z(), a.frames_tracked, a.frames_total);
  md << "\nPer position (calibrated rig), RMS X / Y / Z in mm:\n\n| tip distance | default | paper | plain centroid |\n|---|---|---|---|\n";
  const StabilityArm* d = FindArm(r, "default_calibrated");
  const StabilityArm* p = FindArm(r, "paper_calibrated");
  const StabilityArm* b = FindArm(r, "centroid_calibrated");
  auto cell = [](const StabilityArm* a, std::size_t i) {
    if (!a || i >= a->positions.size()) return std::string("-");
    const auto& q = a->positions[i];
    return fmt::format("{:.4f} / {:.4f} / {:.4f}", q.rms_mm.x(), q.rms_mm.y(), q.rms_mm.z());
  };
  if (d)
    for (std::size_t i = 0; i < d->positions.size(); ++i)
      md << fmt::format("| {:.0f} mm | {} | {} | {} |\n", d->positions[i].distance_mm, cell(d, i), cell(p, i),
                        cell(b, i));
  md << "\n![stability](stability_jitter.png)\n\n";
}

void WriteStaticAccuracy(std::ostream& md, const StaticResult& r) {
  md << fmt::format("## 3. Static accuracy\n\nAn exact \"CMM\" moves tool A 5, 10, 15, 20 mm along the tracker X axis "
                    "at the paper's six positions, {} trial(s) per position (fresh orientation facing the rig "
                    "within 20 deg each), one frame per stop. Error = |tip(s) - tip(0)| - s.\n\n",
                    r.trials_per_position);
  md << "| pipeline / rig | RMSE 5 mm | RMSE 10 mm | RMSE 15 mm | RMSE 20 mm | RMSE all | MAE all | max all | missing moves |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
  md << "| paper (Table 5) | 0.62 | 0.93 | 1.22 | 1.18 | | | | |\n";
  for (const auto& a : r.arms) {
    md << "| " << a.label;
    for (const auto& s : a.per_step) md << " | " << (s.count ? Mm(s.rmse) : std::string("n/a"));
    md << fmt::format(" | {} | {} | {} | {} |\n", Mm(a.overall.rmse), Mm(a.overall.mae), Mm(a.overall.max_abs),
                      a.moves_missing);
  }
  md << "\nPer position, RMSE / MAE over all moves (mm):\n\n| position |";
  for (const auto& a : r.arms) md << " " << a.label << " |";
  md << "\n|---|";
  for (std::size_t i = 0; i < r.arms.size(); ++i) md << "---|";
  md << "\n";
  for (std::size_t p = 0; p < r.positions.size(); ++p) {
    md << "| " << r.positions[p].name << " |";
    for (const auto& a : r.arms) {
      const ErrorStatistics& e = a.per_position[p];
      md << " " << (e.count ? Mm(e.rmse) + " / " + Mm(e.mae) + fmt::format(" ({} moves)", e.count)
                            : std::string("no move measured")) << " |";
    }
    md << "\n";
  }
  md << "\n![static accuracy](static_accuracy.png)\n\n";
}

void WriteDynamicAccuracy(std::ostream& md, const DynamicResult& r) {
  md << fmt::format("## 4. Dynamic accuracy\n\nTool A at {} random poses (facing the rig within 50 deg, 1.2-1.8 m). "
                    "Distances between triangulated markers: D16 = A1-A6 ({:.2f} mm), D14 = A1-A4 ({:.2f} mm), "
                    "D24 = A2-A4 ({:.2f} mm). *max*: the true maximum |error|; *mean*: the mean signed error "
                    "(what the paper's \"max error\" column probably holds).\n\n",
                    r.poses, r.true_mm[0], r.true_mm[1], r.true_mm[2]);
  md << "| pipeline / rig | distance | RMSE (mm) | MAE (mm) | max (mm) | mean signed (mm) | poses |\n|---|---|---|---|---|---|---|\n";
  for (int d = 0; d < 3; ++d)
    md << fmt::format("| paper (Table 6) | {} | {:.3f} | {:.3f} | | {:.3f} (\"max\" column) | 100 |\n", kDistanceNames[d],
                      kPaperDynamicRmseMm[d], kPaperDynamicMaeMm[d], kPaperDynamicMaxColumnMm[d]);
  for (const auto& a : r.arms)
    for (int d = 0; d < 3; ++d) {
      const auto& s = a.per_distance[d];
      md << fmt::format("| {} | {} | {:.3f} | {:.3f} | {:.3f} | {:+.3f} | {} |\n", a.label, kDistanceNames[d], s.rmse,
                        s.mae, s.max_abs, s.mean, s.count);
    }
  md << "\n![distance errors against distance](dynamic_error_vs_distance.png)\n\n"
        "![histograms of distance errors](dynamic_error_histogram.png)\n\n";
}

void WriteTimes(std::ostream& md, const EvaluationReport& report) {
  md << "## Time\n\n";
  for (auto it = report.seconds_per_experiment.begin(); it != report.seconds_per_experiment.end(); ++it)
    md << fmt::format("- {}: {:.1f} s\n", it.key(), it.value().get<double>());
  md << fmt::format("- calibration: {:.1f} s\n", report.calibration.seconds);
}

}  // namespace

nlohmann::json ToJson(const EvaluationReport& report) {
  nlohmann::json j;
  j["seed"] = report.options.seed;
  j["quick"] = report.options.quick;
  j["sizes"] = {{"recognition_frames_per_condition", report.sizes.recognition_frames},
                {"stability_positions", report.sizes.stability_positions},
                {"stability_frames_per_position", report.sizes.stability_frames},
                {"static_trials_per_position", report.sizes.static_trials},
                {"dynamic_poses", report.sizes.dynamic_poses},
                {"calibration_views", report.sizes.calibration_views}};
  j["sensor"] = SensorParametersToJson(report.setup.sensor);
  j["render"] = RenderParametersToJson(report.setup.render);
  const StereoCalibrationResult& c = report.calibration.calibration;
  j["calibration"] = {{"views_given", c.views_given},
                      {"views_used", c.views_used},
                      {"rms_left_px", c.rms_left_px},
                      {"rms_right_px", c.rms_right_px},
                      {"rms_stereo_px", c.rms_stereo_px},
                      {"epipolar_rms_px", c.epipolar_rms_px},
                      {"focal_error_left_px", report.calibration.focal_error_left_px},
                      {"focal_error_right_px", report.calibration.focal_error_right_px},
                      {"baseline_error_mm", report.calibration.baseline_error_mm},
                      {"rotation_error_deg", report.calibration.rotation_error_deg},
                      {"seconds", report.calibration.seconds},
                      {"true_rig", RigJson(report.setup.true_rig)},
                      {"calibrated_rig", RigJson(c.rig)}};
  if (!report.recognition.empty()) {
    j["recognition"] = nlohmann::json::array();
    for (const auto& r : report.recognition) j["recognition"].push_back(ToJson(r));
  }
  if (report.stability) j["stability"] = ToJson(*report.stability);
  if (report.static_accuracy) j["static_accuracy"] = ToJson(*report.static_accuracy);
  if (report.dynamic) j["dynamic_accuracy"] = ToJson(*report.dynamic);
  j["seconds"] = report.seconds;
  j["seconds_per_experiment"] = report.seconds_per_experiment;
  return j;
}

std::string ReportMarkdown(const EvaluationReport& report, const std::string& command_line) {
  std::ostringstream md;
  WriteIntroduction(md, report, command_line);
  WriteSetup(md, report);
  WriteTargets(md, report);
  if (!report.recognition.empty()) WriteRecognition(md, report.recognition);
  if (report.stability) WriteStability(md, *report.stability);
  if (report.static_accuracy) WriteStaticAccuracy(md, *report.static_accuracy);
  if (report.dynamic) WriteDynamicAccuracy(md, *report.dynamic);
  WriteTimes(md, report);
  return md.str();
}

std::vector<std::string> WriteReport(const EvaluationReport& report, const std::string& folder,
                                     const std::string& command_line) {
  fs::create_directories(folder);
  std::vector<std::string> written;
  auto write_text = [&](const std::string& name, const std::string& text) {
    const std::string path = (fs::path(folder) / name).string();
    std::ofstream out(path);
    out << text;
    if (!out) throw std::runtime_error(path + ": could not write");
    written.push_back(path);
  };
  write_text("report.json", ToJson(report).dump(2) + "\n");
  write_text("report.md", ReportMarkdown(report, command_line));
  auto charts = [&](const std::string& name, const std::vector<Chart>& list) {
    if (list.empty()) return;
    const std::string path = (fs::path(folder) / name).string();
    SaveCharts(list, path);
    written.push_back(path);
  };
  if (!report.recognition.empty()) charts("recognition.png", {RecognitionChart(report.recognition)});
  if (report.stability) charts("stability_jitter.png", StabilityCharts(*report.stability));
  if (report.static_accuracy) charts("static_accuracy.png", StaticCharts(*report.static_accuracy));
  if (report.dynamic) {
    charts("dynamic_error_vs_distance.png", DynamicScatterCharts(*report.dynamic));
    charts("dynamic_error_histogram.png", DynamicHistogramCharts(*report.dynamic));
  }
  return written;
}

}  // namespace nir
