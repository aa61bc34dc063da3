// Drives the pivot calibration widget with real poses: a tool rotated about a known tip held in a
// fixed pivot, fed through a LatestPoseBuffer from a producer thread as the pipeline would. The
// truth is the tip and pivot the poses were made from.
#include <QComboBox>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QSignalSpy>
#include <QtTest>

#include <atomic>
#include <random>
#include <thread>

#include "Tracking/latest_pose_buffer.h"
#include "pivot_calibration_widget.h"

namespace {

const Eigen::Vector3d kTip(0.0, 214.14, -13.77);      // the paper's tool tip, tool frame
const Eigen::Vector3d kPivot(40.0, -25.0, 1450.0);     // divot, tracker frame

// A pose of a tool whose tip sits on the pivot: tracker_from_tool * kTip = kPivot (+ noise).
Eigen::Isometry3d PoseAboutPivot(std::mt19937& rng, double noise_mm, bool single_axis) {
  std::uniform_real_distribution<double> angle(-35.0, 35.0);
  std::normal_distribution<double> noise(0.0, noise_mm);
  const double d2r = M_PI / 180.0;
  Eigen::Matrix3d rotation;
  if (single_axis)
    rotation = Eigen::AngleAxisd(angle(rng) * d2r, Eigen::Vector3d::UnitX()).toRotationMatrix();
  else
    rotation = (Eigen::AngleAxisd(angle(rng) * d2r, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(angle(rng) * d2r, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(angle(rng) * d2r, Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotation;
  pose.translation() = kPivot - rotation * kTip + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  return pose;
}

// Puts frames with ToolA (and an invisible ToolB) into the buffer until stopped.
class Producer {
 public:
  Producer(nir::LatestPoseBuffer& buffer, bool single_axis, bool tool_visible = true)
      : thread_([&buffer, single_axis, tool_visible, this] {
          std::mt19937 rng(7);
          for (int i = 0; !stop_.load(); ++i) {
            nir::TrackedFrame frame;
            frame.frame = std::to_string(i);
            nir::ToolPose a;
            a.name = "ToolA";
            a.visible = tool_visible;
            a.tracker_from_tool = PoseAboutPivot(rng, 0.05, single_axis);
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

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace

class PivotCalibrationWidgetTest : public QObject {
  Q_OBJECT

 private slots:
  void collectsComputesAndAcceptsTheTip() {
    nir::LatestPoseBuffer buffer({"ToolA", "ToolB"});
    nir::PivotCalibrationWidget widget;
    widget.setPoseBuffer(&buffer);
    widget.setToolNames({"ToolA", "ToolB"});
    widget.setToolName("ToolA");
    widget.setMethod(nir::PivotMethod::kAlgebraicOneStep);
    widget.setTargetPoseCount(60);
    widget.show();
    QSignalSpy finished(&widget, &nir::PivotCalibrationWidget::collectionFinished);
    QSignalSpy ready(&widget, &nir::PivotCalibrationWidget::resultReady);
    QSignalSpy accepted(&widget, &nir::PivotCalibrationWidget::tipAccepted);
    QVERIFY(!widget.acceptButton()->isEnabled());

    Producer producer(buffer, false);
    QTest::mouseClick(widget.collectButton(), Qt::LeftButton);
    QVERIFY(widget.isCollecting());
    QTRY_VERIFY_WITH_TIMEOUT(widget.progressBar()->value() > 0, 5000);
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 10000);
    QCOMPARE(widget.collectedPoseCount(), 60);
    QCOMPARE(widget.progressBar()->value(), 60);
    // Collection ends by computing with the chosen method.
    QCOMPARE(ready.count(), 1);
    QVERIFY(widget.result().has_value());
    const nir::PivotResult& result = *widget.result();
    QVERIFY2((result.tip_in_tool - kTip).norm() < 0.2, "tip off by more than 0.2 mm");
    QVERIFY2((result.pivot_in_tracker - kPivot).norm() < 0.2, "pivot off by more than 0.2 mm");
    // Noise of 0.05 mm per axis: residuals of about sqrt(3) * 0.05.
    QVERIFY(result.rms_mm > 0.02 && result.rms_mm < 0.2);
    QVERIFY(widget.rotationLabel()->text().contains("deg"));
    QVERIFY(widget.resultLabel()->text().contains("214."));

    // Another method on the same poses agrees.
    widget.setMethod(nir::PivotMethod::kSphereFit);
    QTest::mouseClick(widget.computeButton(), Qt::LeftButton);
    QVERIFY(widget.result().has_value());
    QCOMPARE(widget.result()->method, nir::PivotMethod::kSphereFit);
    QVERIFY((widget.result()->tip_in_tool - kTip).norm() < 0.3);

    QVERIFY(widget.acceptButton()->isEnabled());
    QTest::mouseClick(widget.acceptButton(), Qt::LeftButton);
    QCOMPARE(accepted.count(), 1);
    const QList<QVariant> args = accepted.takeFirst();
    QCOMPARE(args.at(0).toString(), QString("ToolA"));
    const Eigen::Vector3d tip(args.at(1).toDouble(), args.at(2).toDouble(), args.at(3).toDouble());
    QVERIFY((tip - widget.result()->tip_in_tool).norm() < 1e-12);
    QCOMPARE(args.at(4).toDouble(), widget.result()->rms_mm);
  }

  void rejectDiscardsTheResult() {
    nir::LatestPoseBuffer buffer({"ToolA"});
    nir::PivotCalibrationWidget widget;
    widget.setPoseBuffer(&buffer);
    widget.setToolNames({"ToolA"});
    widget.setTargetPoseCount(30);
    QSignalSpy rejected(&widget, &nir::PivotCalibrationWidget::rejected);
    QSignalSpy accepted(&widget, &nir::PivotCalibrationWidget::tipAccepted);
    Producer producer(buffer, false);
    widget.startCollecting();
    QTRY_VERIFY_WITH_TIMEOUT(widget.result().has_value(), 10000);
    QTest::mouseClick(widget.rejectButton(), Qt::LeftButton);
    QCOMPARE(rejected.count(), 1);
    QVERIFY(!widget.result().has_value());
    QCOMPARE(widget.collectedPoseCount(), 0);
    QVERIFY(!widget.acceptButton()->isEnabled());
    QTest::mouseClick(widget.acceptButton(), Qt::LeftButton);
    QCOMPARE(accepted.count(), 0);
  }

  void singleAxisRotationIsRefused() {
    // Rotating about one axis leaves the tip undetermined along it: no result, a reason, no accept.
    nir::LatestPoseBuffer buffer({"ToolA"});
    nir::PivotCalibrationWidget widget;
    widget.setPoseBuffer(&buffer);
    widget.setToolNames({"ToolA"});
    widget.setTargetPoseCount(40);
    QSignalSpy failed(&widget, &nir::PivotCalibrationWidget::calibrationFailed);
    Producer producer(buffer, true);
    widget.startCollecting();
    QTRY_COMPARE_WITH_TIMEOUT(failed.count(), 1, 10000);
    QVERIFY(!widget.result().has_value());
    QVERIFY(!widget.lastError().isEmpty());
    QVERIFY(widget.resultLabel()->text().contains("failed"));
    QVERIFY(!widget.acceptButton()->isEnabled());
  }

  void invisibleToolsAreNotCollected() {
    nir::LatestPoseBuffer buffer({"ToolA"});
    nir::PivotCalibrationWidget widget;
    widget.setPoseBuffer(&buffer);
    widget.setToolNames({"ToolA"});
    Producer producer(buffer, false, /*tool_visible=*/false);
    widget.startCollecting();
    QTest::qWait(300);
    QCOMPARE(widget.collectedPoseCount(), 0);
    widget.stopCollecting();
    QVERIFY(!widget.computeButton()->isEnabled());
  }
};

QTEST_MAIN(PivotCalibrationWidgetTest)
#include "pivot_calibration_widget_test.moc"
