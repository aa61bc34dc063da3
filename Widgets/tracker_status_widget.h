// Per-tool tracking status for the operator: visible (valid), registration error (FRE), visible-pose
// rate and age of the last report, plus the pipeline's error if it stopped. Reads a
// LatestPoseBuffer on the GUI thread (its own timer) or is fed snapshots with showSnapshot().
#pragma once

#include <QWidget>

class QLabel;
class QTableWidget;
class QTimer;

namespace nir {

class LatestPoseBuffer;
struct PoseSnapshot;

class TrackerStatusWidget : public QWidget {
  Q_OBJECT

 public:
  enum Column { kTool = 0, kVisible, kFre, kRate, kAge, kColumnCount };

  explicit TrackerStatusWidget(QWidget* parent = nullptr);
  ~TrackerStatusWidget() override;

  // Polls `buffer` every interval_ms (not owned; null stops polling).
  void setPoseBuffer(const LatestPoseBuffer* buffer, int interval_ms = 100);

  QTableWidget* table() const { return table_; }
  QLabel* messageLabel() const { return message_; }
  // The text in row (tool) and column, empty when out of range.
  QString cellText(int row, Column column) const;

 public slots:
  void showSnapshot(const nir::PoseSnapshot& snapshot);
  void refresh();  // from the buffer

 private:
  const LatestPoseBuffer* buffer_ = nullptr;
  QTableWidget* table_;
  QLabel* message_;
  QTimer* timer_;
};

}  // namespace nir
