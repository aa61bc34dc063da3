// Drives the pivot calibration widget with real poses through SlicerIGT's workflow: countdown,
// pivot sampling that stops by itself at the target count and error, the spin step, flip, accept or
// discard, and the result written into the tool file. Poses are of a tool rotated about a known tip
// held in a fixed pivot, or spun about a known shaft, fed through a LatestPoseBuffer from a
// producer thread as the pipeline would. The truth is the tip, pivot and shaft the poses were made
// from. With NIR_WIDGET_SCREENSHOT set, the finished workflow is saved there as a PNG
// (docs/images/pivot_calibration_widget.png).
#include <QComboBox>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QSignalSpy>
#include <QtTest>

#include <atomic>
#include <filesystem>
#include <random>
#include <thread>

#include "Geometry/tool_definition.h"
#include "Testing/random_draws.h"
#include "Tracking/latest_pose_buffer.h"
#include "pivot_calibration_widget.h"

namespace {

const Eigen::Vector3d kTip(0.0, 214.14, -13.77);      // the paper's tool tip, tool frame
const Eigen::Vector3d kPivot(40.0, -25.0, 1450.0);     // divot, tracker frame
// The shaft from the tip toward the markers, 6 deg off the tip offset's direction.
const Eigen::Vector3d kShaft =
    (Eigen::AngleAxisd(6.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()) * -kTip.normalized())
        .normalized();

enum class Motion { kPivot, kSingleAxis, kSpin };

// A pose of a tool whose tip sits on the pivot: tracker_from_tool * kTip = kPivot (+ noise).
Eigen::Isometry3d PoseAboutPivot(std::mt19937& rng, double noise_mm, Motion motion) {
  std::uniform_real_distribution<double> angle(-35.0, 35.0);
  std::uniform_real_distribution<double> turn(0.0, 2.0 * M_PI);
  std::normal_distribution<double> noise(0.0, noise_mm);
  const double d2r = M_PI / 180.0;
  Eigen::Matrix3d rotation;
  switch (motion) {
    case Motion::kSingleAxis:
      rotation = Eigen::AngleAxisd(angle(rng) * d2r, Eigen::Vector3d::UnitX()).toRotationMatrix();
      break;
    case Motion::kPivot: {
      const Eigen::Vector3d about = nir::testing::DrawVector3(angle, rng) * d2r;  // x, y, z
      rotation = (Eigen::AngleAxisd(about.x(), Eigen::Vector3d::UnitX()) *
                  Eigen::AngleAxisd(about.y(), Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(about.z(), Eigen::Vector3d::UnitZ()))
                     .toRotationMatrix();
      break;
    }
    case Motion::kSpin:  // about the shaft through the tip, the shaft itself held still
      rotation = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized()) *
                 Eigen::AngleAxisd(turn(rng), kShaft);
      break;
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotation;
  pose.translation() = kPivot - rotation * kTip + nir::testing::DrawVector3(noise, rng);
  return pose;
}

// Puts frames with ToolA (and an invisible ToolB) into the buffer until stopped.
class Producer {
 public:
  Producer(nir::LatestPoseBuffer& buffer, Motion motion, bool tool_visible = true,
           double noise_mm = 0.05)
      : motion_(static_cast<int>(motion)),
        thread_([&buffer, tool_visible, noise_mm, this] {
          std::mt19937 rng(7);
          for (int i = 0; !stop_.load(); ++i) {
            nir::TrackedFrame frame;
            frame.frame = std::to_string(i);
            nir::ToolPose a;
            a.name = "ToolA";
            a.visible = tool_visible;
            a.tracker_from_tool =
                PoseAboutPivot(rng, noise_mm, static_cast<Motion>(motion_.load()));
            nir::ToolPose b;
            b.name = "ToolB";
            frame.tools = {a, b};
            buffer.Put(frame);
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
          }
        }) {}
  ~Producer() {
    stop_.store(true);
    thread_.join();
  }
  void setMotion(Motion motion) { motion_.store(static_cast<int>(motion)); }

 private:
  std::atomic<bool> stop_{false};
  std::atomic<int> motion_;
  std::thread thread_;
};

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

std::string ScratchFile(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("nir_pivot_widget_" + std::to_string(QCoreApplication::applicationPid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

// ToolA's definition file, with an old tip.
std::string WriteToolFile(const std::string& name, const std::string& tool_name) {
  nir::ToolDefinition tool = nir::PaperTool('A');
  tool.name = tool_name;
  tool.tip = Eigen::Vector3d(1.0, 2.0, 3.0);
  tool.tip_orientation = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const std::string path = ScratchFile(name);
  nir::SaveToolDefinition(tool, path);
  return path;
}

Eigen::Matrix4d FromRowMajor(const QVector<double>& values) {
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = values.at(4 * r + c);
  return m;
}

void Configure(nir::PivotCalibrationWidget& widget, nir::LatestPoseBuffer& buffer) {
  widget.setPoseBuffer(&buffer);
  widget.setToolNames({"ToolA", "ToolB"});
  widget.setToolName("ToolA");
  widget.setCountdownSeconds(0);
}

}  // namespace

class PivotCalibrationWidgetTest : public QObject {
  Q_OBJECT

 private slots:
  void wholeWorkflowPivotSpinFlipAcceptWritesTheToolFile() {
    nir::LatestPoseBuffer buffer({"ToolA", "ToolB"});
    nir::PivotCalibrationWidget widget;
    Configure(widget, buffer);
    widget.setMethod(nir::PivotMethod::kAlgebraicOneStep);
    widget.setCountdownSeconds(1);
    widget.setTargetPoseCount(60);
    widget.setTargetError(1.0);
    widget.setSpinTargetPoseCount(40);
    widget.setSpinTargetError(0.01);
    const std::string tool_file = WriteToolFile("ToolA.json", "ToolA");
    widget.setToolFile("ToolA", QString::fromStdString(tool_file));
    widget.resize(760, 520);
    widget.show();
    QSignalSpy finished(&widget, &nir::PivotCalibrationWidget::collectionFinished);
    QSignalSpy ready(&widget, &nir::PivotCalibrationWidget::resultReady);
    QSignalSpy spin_finished(&widget, &nir::PivotCalibrationWidget::spinFinished);
    QSignalSpy accepted(&widget, &nir::PivotCalibrationWidget::tipAccepted);
    QSignalSpy accepted_frame(&widget, &nir::PivotCalibrationWidget::tipTransformAccepted);
    QSignalSpy written(&widget, &nir::PivotCalibrationWidget::toolFileWritten);
    QVERIFY(!widget.acceptButton()->isEnabled());
    QVERIFY(!widget.spinButton()->isEnabled());

    Producer producer(buffer, Motion::kPivot);
    // Countdown: nothing is sampled while it runs, though the tool is tracked.
    QTest::mouseClick(widget.collectButton(), Qt::LeftButton);
    QVERIFY(widget.isCountingDown());
    QVERIFY(!widget.isCollecting());
    QVERIFY(widget.statusLabel()->text().contains("starts in 1 s"));
    QTest::qWait(400);
    QCOMPARE(widget.collectedPoseCount(), 0);
    QTRY_VERIFY_WITH_TIMEOUT(widget.isCollecting(), 3000);
    QTRY_VERIFY_WITH_TIMEOUT(widget.progressBar()->value() > 0, 5000);
    // Auto-stop: at the target count the mean error (~0.08 mm) is below the 1 mm target.
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 10000);
    QCOMPARE(widget.collectedPoseCount(), 60);
    QCOMPARE(widget.progressBar()->value(), 60);
    QCOMPARE(ready.count(), 1);
    QVERIFY(widget.stage() == nir::PivotCalibrationWidget::Stage::kPivotDone);
    QVERIFY(widget.result().has_value());
    const nir::PivotResult& result = *widget.result();
    QVERIFY2((result.tip_in_tool - kTip).norm() < 0.2, "tip off by more than 0.2 mm");
    QVERIFY2((result.pivot_in_tracker - kPivot).norm() < 0.2, "pivot off by more than 0.2 mm");
    QVERIFY(result.mean_distance_mm <= 1.0);
    QVERIFY(widget.resultLabel()->text().contains("214."));
    QVERIFY(widget.resultLabel()->text().contains("scikit-surgerycalibration"));
    QVERIFY(widget.resultLabel()->text().contains("SlicerIGT"));
    QVERIFY(widget.rotationLabel()->text().contains("from the first pose"));

    // Spin step: the tool turns about its shaft; the tip frame's -Z must come out along it.
    producer.setMotion(Motion::kSpin);
    QVERIFY(widget.spinButton()->isEnabled());
    QTest::mouseClick(widget.spinButton(), Qt::LeftButton);
    QVERIFY(widget.isCountingDown());
    QVERIFY(widget.statusLabel()->text().contains("Spin sampling starts in 1 s"));
    QTRY_COMPARE_WITH_TIMEOUT(spin_finished.count(), 1, 10000);
    QCOMPARE(widget.collectedSpinPoseCount(), 40);
    QVERIFY(widget.stage() == nir::PivotCalibrationWidget::Stage::kSpinDone);
    QVERIFY(widget.spinResult().has_value());
    QVERIFY(AngleDeg(widget.spinResult()->shaft_in_tool, kShaft) < 0.01);
    const Eigen::Isometry3d frame = widget.toolFromTip();
    QVERIFY((frame.translation() - result.tip_in_tool).norm() < 1e-12);
    QVERIFY(AngleDeg(frame.linear() * Eigen::Vector3d(0, 0, -1), kShaft) < 0.01);
    QVERIFY(widget.spinLabel()->text().contains("Shaft"));
    // The pivot result is kept through the spin.
    QVERIFY((widget.result()->tip_in_tool - result.tip_in_tool).norm() == 0.0);

    // Flip reverses the shaft; flipping back restores it.
    QVERIFY(widget.flipButton()->isEnabled());
    QTest::mouseClick(widget.flipButton(), Qt::LeftButton);
    QVERIFY(AngleDeg(widget.spinResult()->shaft_in_tool, -kShaft) < 0.01);
    QTest::mouseClick(widget.flipButton(), Qt::LeftButton);
    QVERIFY((widget.toolFromTip().matrix() - frame.matrix()).norm() < 1e-12);

    if (const QByteArray shot = qgetenv("NIR_WIDGET_SCREENSHOT"); !shot.isEmpty()) {
      QVERIFY(widget.grab().save(QString::fromLocal8Bit(shot)));
    }

    QVERIFY(widget.acceptButton()->isEnabled());
    QTest::mouseClick(widget.acceptButton(), Qt::LeftButton);
    QCOMPARE(accepted.count(), 1);
    const QList<QVariant> args = accepted.takeFirst();
    QCOMPARE(args.at(0).toString(), QString("ToolA"));
    const Eigen::Vector3d tip(args.at(1).toDouble(), args.at(2).toDouble(), args.at(3).toDouble());
    QVERIFY((tip - result.tip_in_tool).norm() < 1e-12);
    QCOMPARE(args.at(4).toDouble(), result.rms_mm);
    QCOMPARE(accepted_frame.count(), 1);
    const QList<QVariant> frame_args = accepted_frame.takeFirst();
    QCOMPARE(frame_args.at(0).toString(), QString("ToolA"));
    const QVector<double> values = frame_args.at(1).value<QVector<double>>();
    QCOMPARE(values.size(), 16);
    QVERIFY((FromRowMajor(values) - frame.matrix()).norm() < 1e-12);
    QCOMPARE(values.at(3), result.tip_in_tool.x());  // row-major: the translation ends rows 0-2
    QCOMPARE(values.at(7), result.tip_in_tool.y());
    QCOMPARE(values.at(11), result.tip_in_tool.z());
    QCOMPARE(values.at(15), 1.0);

    // Written into the tool file: tip and orientation read back as accepted.
    QCOMPARE(written.count(), 1);
    const nir::ToolDefinition saved = nir::LoadToolDefinition(tool_file);
    QVERIFY(saved.tip.has_value() && saved.tip_orientation.has_value());
    QVERIFY((*saved.tip - result.tip_in_tool).norm() < 1e-12);
    QVERIFY((*saved.tip_orientation - frame.linear()).norm() < 1e-12);
    QCOMPARE(saved.markers.size(), std::size_t{6});
    QVERIFY(widget.statusLabel()->text().contains("written"));
    QVERIFY(!widget.acceptButton()->isEnabled());
  }

  void autoStopWaitsForTheTargetErrorThenRefusesAtTheLimit() {
    // A 0.001 mm target cannot be met at 0.05 mm noise: sampling goes on past the target count and
    // at the time limit the calibration is refused as SlicerIGT does: "error is too high".
    nir::LatestPoseBuffer buffer({"ToolA", "ToolB"});
    nir::PivotCalibrationWidget widget;
    Configure(widget, buffer);
    widget.setTargetPoseCount(20);
    widget.setTargetError(0.001);
    widget.setSamplingLimitSeconds(1.5);
    QSignalSpy failed(&widget, &nir::PivotCalibrationWidget::calibrationFailed);
    Producer producer(buffer, Motion::kPivot);
    widget.startCollecting();
    QTRY_VERIFY_WITH_TIMEOUT(widget.collectedPoseCount() > 25, 5000);
    QVERIFY(widget.isCollecting());
    QVERIFY(widget.statusLabel()->text().contains("above the 0.001 mm target"));
    QTRY_COMPARE_WITH_TIMEOUT(failed.count(), 1, 5000);
    QVERIFY(widget.lastOutcome() == nir::CalibrationOutcome::kHighError);
    QVERIFY(widget.lastError().contains("error is too high"));
    QVERIFY(!widget.result().has_value());
    QVERIFY(!widget.acceptButton()->isEnabled());
    QVERIFY(!widget.spinButton()->isEnabled());
    // Computing by hand shows the result without the limit.
    QVERIFY(widget.compute());
    QVERIFY(widget.acceptButton()->isEnabled());
  }

  void pivotWithoutSpinAcceptsAnIdentityRotation() {
    nir::LatestPoseBuffer buffer({"ToolA", "ToolB"});
    nir::PivotCalibrationWidget widget;
    Configure(widget, buffer);
    widget.setTargetPoseCount(30);
    const std::string tool_file = WriteToolFile("ToolA_plain.json", "ToolA");
    widget.setToolFile("ToolA", QString::fromStdString(tool_file));
    QSignalSpy accepted_frame(&widget, &nir::PivotCalibrationWidget::tipTransformAccepted);
    Producer producer(buffer, Motion::kPivot);
    widget.startCollecting();
    QTRY_VERIFY_WITH_TIMEOUT(widget.result().has_value(), 10000);
    widget.accept();
    QCOMPARE(accepted_frame.count(), 1);
    const Eigen::Matrix4d m = FromRowMajor(accepted_frame.takeFirst().at(1).value<QVector<double>>());
    QVERIFY((m.topLeftCorner<3, 3>() - Eigen::Matrix3d::Identity()).norm() == 0.0);
    QVERIFY((m.topRightCorner<3, 1>() - widget.result()->tip_in_tool).norm() < 1e-12);
    // The file's earlier orientation is removed with the new, unoriented tip.
    const nir::ToolDefinition saved = nir::LoadToolDefinition(tool_file);
    QVERIFY(!saved.tip_orientation.has_value());
    QVERIFY((*saved.tip - widget.result()->tip_in_tool).norm() < 1e-12);
  }

  void aToolFileOfAnotherToolIsNotOverwritten() {
    nir::LatestPoseBuffer buffer({"ToolA", "ToolB"});
    nir::PivotCalibrationWidget widget;
    Configure(widget, buffer);
    widget.setTargetPoseCount(30);
    const std::string tool_file = WriteToolFile("Other.json", "ToolB");
    const auto before = std::filesystem::last_write_time(tool_file);
    widget.setToolFile("ToolA", QString::fromStdString(tool_file));
    QSignalSpy file_failed(&widget, &nir::PivotCalibrationWidget::toolFileFailed);
    QSignalSpy accepted(&widget, &nir::PivotCalibrationWidget::tipAccepted);
    Producer producer(buffer, Motion::kPivot);
    widget.startCollecting();
    QTRY_VERIFY_WITH_TIMEOUT(widget.result().has_value(), 10000);
    widget.accept();
    QCOMPARE(accepted.count(), 1);
    QCOMPARE(file_failed.count(), 1);
    QVERIFY(file_failed.takeFirst().at(1).toString().contains("ToolB"));
    QVERIFY(std::filesystem::last_write_time(tool_file) == before);
    QVERIFY((*nir::LoadToolDefinition(tool_file).tip - Eigen::Vector3d(1, 2, 3)).norm() == 0.0);
  }

  void rejectDiscardsTheResult() {
    nir::LatestPoseBuffer buffer({"ToolA"});
    nir::PivotCalibrationWidget widget;
    Configure(widget, buffer);
    widget.setToolNames({"ToolA"});
    widget.setTargetPoseCount(30);
    QSignalSpy rejected(&widget, &nir::PivotCalibrationWidget::rejected);
    QSignalSpy accepted(&widget, &nir::PivotCalibrationWidget::tipAccepted);
    Producer producer(buffer, Motion::kPivot);
    widget.startCollecting();
    QTRY_VERIFY_WITH_TIMEOUT(widget.result().has_value(), 10000);
    QTest::mouseClick(widget.rejectButton(), Qt::LeftButton);
    QCOMPARE(rejected.count(), 1);
    QVERIFY(!widget.result().has_value());
    QCOMPARE(widget.collectedPoseCount(), 0);
    QVERIFY(widget.stage() == nir::PivotCalibrationWidget::Stage::kIdle);
    QVERIFY(!widget.acceptButton()->isEnabled());
    QTest::mouseClick(widget.acceptButton(), Qt::LeftButton);
    QCOMPARE(accepted.count(), 0);
  }

  void singleAxisRotationIsRefused() {
    // Rotating about one axis leaves the tip undetermined along it: at the time limit no result, the
    // outcome "not enough variation", no accept.
    nir::LatestPoseBuffer buffer({"ToolA"});
    nir::PivotCalibrationWidget widget;
    Configure(widget, buffer);
    widget.setToolNames({"ToolA"});
    widget.setTargetPoseCount(40);
    widget.setSamplingLimitSeconds(1.5);
    QSignalSpy failed(&widget, &nir::PivotCalibrationWidget::calibrationFailed);
    Producer producer(buffer, Motion::kSingleAxis);
    widget.startCollecting();
    QTRY_COMPARE_WITH_TIMEOUT(failed.count(), 1, 10000);
    QVERIFY(!widget.result().has_value());
    QVERIFY(widget.lastOutcome() == nir::CalibrationOutcome::kNotEnoughVariation);
    QVERIFY(widget.lastError().contains("not enough variation"));
    QVERIFY(widget.resultLabel()->text().contains("failed"));
    QVERIFY(!widget.acceptButton()->isEnabled());
  }

  void inputFilterSkipsAToolHeldStill() {
    nir::PivotCalibrationWidget widget;
    widget.setToolNames({"ToolA"});
    widget.setCountdownSeconds(0);
    widget.startCollecting();
    QVERIFY(widget.isCollecting());
    std::mt19937 rng(3);
    const Eigen::Isometry3d still = PoseAboutPivot(rng, 0.0, Motion::kPivot);
    for (int i = 0; i < 5; ++i) widget.addPose(still);
    QCOMPARE(widget.collectedPoseCount(), 1);
    QCOMPARE(widget.skippedPoseCount(), 4);
    // With the filter off every pose counts.
    widget.setInputFilters({0.0, 0.0}, {0.0, 0.0});
    widget.startCollecting();
    for (int i = 0; i < 5; ++i) widget.addPose(still);
    QCOMPARE(widget.collectedPoseCount(), 5);
  }

  void invisibleToolsAreNotCollected() {
    nir::LatestPoseBuffer buffer({"ToolA"});
    nir::PivotCalibrationWidget widget;
    Configure(widget, buffer);
    widget.setToolNames({"ToolA"});
    Producer producer(buffer, Motion::kPivot, /*tool_visible=*/false);
    widget.startCollecting();
    QVERIFY(widget.isCollecting());
    QTest::qWait(300);
    QCOMPARE(widget.collectedPoseCount(), 0);
    widget.stopCollecting();
    QVERIFY(!widget.computeButton()->isEnabled());
    QVERIFY(widget.lastOutcome() == nir::CalibrationOutcome::kNotEnoughPoints);
  }
};

QTEST_MAIN(PivotCalibrationWidgetTest)
#include "pivot_calibration_widget_test.moc"
