// The tracker status widget against LatestPoseBuffer contents made by hand.
#include <QLabel>
#include <QTableWidget>
#include <QtTest>

#include "Tracking/latest_pose_buffer.h"
#include "tracker_status_widget.h"

namespace {

nir::TrackedFrame Frame(const std::string& name, bool a_visible, double a_fre) {
  nir::TrackedFrame frame;
  frame.frame = name;
  nir::ToolPose a;
  a.name = "ToolA";
  a.visible = a_visible;
  a.fre_mm = a_fre;
  nir::ToolPose b;
  b.name = "ToolB";
  frame.tools = {a, b};
  return frame;
}

}  // namespace

class TrackerStatusWidgetTest : public QObject {
  Q_OBJECT

 private slots:
  void showsEveryToolWithVisibilityFreAndRate() {
    using Clock = nir::LatestPoseBuffer::Clock;
    nir::LatestPoseBuffer buffer({"ToolA", "ToolB"}, 0.25, 1.0);
    const auto t0 = Clock::now();
    for (int i = 0; i < 20; ++i)  // 20 Hz for one second
      buffer.Put(Frame(std::to_string(i), true, 0.125), t0 + std::chrono::milliseconds(50 * i));
    nir::TrackerStatusWidget widget;
    widget.showSnapshot(buffer.Latest(t0 + std::chrono::milliseconds(950)));
    using W = nir::TrackerStatusWidget;
    QCOMPARE(widget.table()->rowCount(), 2);
    QCOMPARE(widget.cellText(0, W::kTool), QString("ToolA"));
    QCOMPARE(widget.cellText(0, W::kVisible), QString("yes"));
    QCOMPARE(widget.cellText(0, W::kFre), QString("0.125"));
    QCOMPARE(widget.cellText(0, W::kRate), QString("20.0"));
    QCOMPARE(widget.cellText(0, W::kAge), QString("0.00"));
    QCOMPARE(widget.cellText(1, W::kTool), QString("ToolB"));
    QCOMPARE(widget.cellText(1, W::kVisible), QString("no"));
    QCOMPARE(widget.cellText(1, W::kFre), QString("-"));
    QCOMPARE(widget.messageLabel()->text(), QString("Frame 19"));

    // Half a second later without frames the pose is stale, not tracked.
    widget.showSnapshot(buffer.Latest(t0 + std::chrono::milliseconds(1450)));
    QCOMPARE(widget.cellText(0, W::kVisible), QString("stale"));
    QCOMPARE(widget.cellText(0, W::kFre), QString("-"));
  }

  void showsThePipelineError() {
    nir::LatestPoseBuffer buffer({"ToolA"});
    buffer.Put(Frame("0", true, 0.1));
    buffer.SetError("camera LEFT01 lost");
    nir::TrackerStatusWidget widget;
    widget.setPoseBuffer(&buffer, 20);
    QTRY_VERIFY(widget.messageLabel()->text().contains("camera LEFT01 lost"));
    QCOMPARE(widget.cellText(0, nir::TrackerStatusWidget::kVisible), QString("no"));
  }

  void waitsForTheFirstFrame() {
    nir::LatestPoseBuffer buffer({"ToolA"});
    nir::TrackerStatusWidget widget;
    widget.setPoseBuffer(&buffer);
    QCOMPARE(widget.messageLabel()->text(), QString("Waiting for the first frame"));
    QCOMPARE(widget.cellText(0, nir::TrackerStatusWidget::kAge), QString("-"));
  }
};

QTEST_MAIN(TrackerStatusWidgetTest)
#include "tracker_status_widget_test.moc"
