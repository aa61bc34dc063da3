// Tracker status table: presentation of LatestPoseBuffer snapshots.
#include "tracker_status_widget.h"

#include <QHeaderView>
#include <QLabel>
#include <QTableWidget>
#include <QTimer>
#include <QVBoxLayout>

#include "Tracking/latest_pose_buffer.h"

namespace nir {

TrackerStatusWidget::TrackerStatusWidget(QWidget* parent) : QWidget(parent) {
  table_ = new QTableWidget(0, kColumnCount, this);
  table_->setObjectName("toolTable");
  table_->setHorizontalHeaderLabels(
      {tr("Tool"), tr("Visible"), tr("FRE (mm)"), tr("Rate (Hz)"), tr("Age (s)")});
  table_->verticalHeader()->setVisible(false);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  message_ = new QLabel(this);
  message_->setObjectName("messageLabel");
  message_->setWordWrap(true);
  auto* layout = new QVBoxLayout(this);
  layout->addWidget(table_);
  layout->addWidget(message_);
  timer_ = new QTimer(this);
  connect(timer_, &QTimer::timeout, this, &TrackerStatusWidget::refresh);
}

TrackerStatusWidget::~TrackerStatusWidget() = default;

void TrackerStatusWidget::setPoseBuffer(const LatestPoseBuffer* buffer, int interval_ms) {
  buffer_ = buffer;
  if (buffer_) {
    timer_->start(interval_ms);
    refresh();
  } else {
    timer_->stop();
  }
}

void TrackerStatusWidget::refresh() {
  if (buffer_) showSnapshot(buffer_->Latest());
}

QString TrackerStatusWidget::cellText(int row, Column column) const {
  const QTableWidgetItem* item = table_->item(row, column);
  return item ? item->text() : QString();
}

void TrackerStatusWidget::showSnapshot(const PoseSnapshot& snapshot) {
  table_->setRowCount(static_cast<int>(snapshot.tools.size()));
  auto set = [this](int row, Column column, const QString& text, const QColor& colour = QColor()) {
    QTableWidgetItem* item = table_->item(row, column);
    if (item == nullptr) {
      item = new QTableWidgetItem;
      table_->setItem(row, column, item);
    }
    item->setText(text);
    item->setForeground(colour.isValid() ? QBrush(colour) : QBrush());
  };
  for (int row = 0; row < static_cast<int>(snapshot.tools.size()); ++row) {
    const ToolPoseStatus& tool = snapshot.tools[static_cast<std::size_t>(row)];
    set(row, kTool, QString::fromStdString(tool.pose.name));
    // A pose that is visible but stale is not shown as tracked.
    QString visible = tr("no");
    if (tool.valid)
      visible = tr("yes");
    else if (tool.pose.visible && tool.reports > 0 && !snapshot.error)
      visible = tr("stale");
    set(row, kVisible, visible, tool.valid ? QColor(Qt::darkGreen) : QColor(Qt::red));
    set(row, kFre, tool.valid ? QString::number(tool.pose.fre_mm, 'f', 3) : QStringLiteral("-"));
    set(row, kRate, QString::number(tool.visible_rate_hz, 'f', 1));
    set(row, kAge, tool.age_s < 0 ? QStringLiteral("-") : QString::number(tool.age_s, 'f', 2));
  }
  if (snapshot.error)
    message_->setText(tr("Tracking stopped: %1").arg(QString::fromStdString(*snapshot.error)));
  else if (snapshot.sequence == 0)
    message_->setText(tr("Waiting for the first frame"));
  else
    message_->setText(tr("Frame %1").arg(QString::fromStdString(snapshot.frame)));
}

}  // namespace nir
