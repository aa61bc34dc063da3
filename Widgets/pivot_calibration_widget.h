// Pivot calibration of a tool's tip offset: collects poses of the chosen tool while it is rotated
// about its tip in a divot, shows progress and the rotation range covered, computes the tip with the
// chosen method (Calibration/pivot_calibration.h: Yaniv 2015) and lets the user accept or reject it.
// Poses come from a LatestPoseBuffer (polled on the GUI thread; only valid, new poses count) or are
// pushed with addPose().
#pragma once

#include <QWidget>

#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "Calibration/pivot_calibration.h"

class QComboBox;
class QLabel;
class QProgressBar;
class QPushButton;
class QSpinBox;
class QTimer;

namespace nir {

class LatestPoseBuffer;

class PivotCalibrationWidget : public QWidget {
  Q_OBJECT

 public:
  explicit PivotCalibrationWidget(QWidget* parent = nullptr);
  ~PivotCalibrationWidget() override;

  // The buffer to collect from; not owned, must outlive the widget or be reset to null.
  void setPoseBuffer(const LatestPoseBuffer* buffer);
  void setToolNames(const QStringList& names);
  QString toolName() const;
  void setToolName(const QString& name);
  PivotMethod method() const;
  void setMethod(PivotMethod method);
  int targetPoseCount() const;
  void setTargetPoseCount(int count);
  // Minimum requirements passed to CalibratePivot (method is taken from the method box).
  void setPivotOptions(const PivotOptions& options);

  bool isCollecting() const;
  int collectedPoseCount() const;
  const std::vector<Eigen::Isometry3d>& collectedPoses() const { return poses_; }
  // The last successful computation; empty after a failure, clear() or reject().
  const std::optional<PivotResult>& result() const { return result_; }
  // The reason the last computation failed, empty if it did not.
  QString lastError() const { return last_error_; }

  // Named children, for tests and for embedding in .ui layouts.
  QComboBox* toolBox() const { return tool_box_; }
  QComboBox* methodBox() const { return method_box_; }
  QPushButton* collectButton() const { return collect_button_; }
  QPushButton* computeButton() const { return compute_button_; }
  QPushButton* acceptButton() const { return accept_button_; }
  QPushButton* rejectButton() const { return reject_button_; }
  QProgressBar* progressBar() const { return progress_; }
  QLabel* rotationLabel() const { return rotation_label_; }
  QLabel* resultLabel() const { return result_label_; }

 public slots:
  void startCollecting();   // clears earlier poses
  void stopCollecting();
  void addPose(const Eigen::Isometry3d& tracker_from_tool);
  bool compute();           // with the collected poses and the chosen method
  void accept();            // emits tipAccepted for the current result
  void reject();
  void clear();

 signals:
  void collectionFinished();
  void resultReady();
  void calibrationFailed(const QString& reason);
  // tip_in_tool (mm, tool frame) of `tool`; rms_mm the pivot residual.
  void tipAccepted(const QString& tool, double x, double y, double z, double rms_mm);
  void rejected();

 private slots:
  void poll();

 private:
  void updateState();

  const LatestPoseBuffer* buffer_ = nullptr;
  PivotOptions options_;
  std::vector<Eigen::Isometry3d> poses_;
  std::uint64_t last_sequence_ = 0;
  bool collecting_ = false;
  std::optional<PivotResult> result_;
  QString result_tool_;
  QString last_error_;

  QComboBox* tool_box_;
  QComboBox* method_box_;
  QSpinBox* target_box_;
  QPushButton* collect_button_;
  QPushButton* compute_button_;
  QPushButton* accept_button_;
  QPushButton* reject_button_;
  QProgressBar* progress_;
  QLabel* rotation_label_;
  QLabel* result_label_;
  QTimer* timer_;
};

}  // namespace nir
