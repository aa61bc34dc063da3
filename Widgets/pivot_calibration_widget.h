// Pivot and spin calibration of a tool's tip, with the workflow of SlicerIGT's Pivot Calibration
// module (SlicerIGT PivotCalibration/qSlicerPivotCalibrationModuleWidget.cxx and
// Logic/vtkSlicerPivotCalibrationLogic.cxx): a countdown before sampling; sampling through IGSIO's
// input filter (a pose within 3 mm or 5 deg of the last kept one is skipped; 0 mm and 5 deg while
// spinning); sampling stops by itself once the target pose count is reached with a mean error at
// or below the target error (auto-calibration), or at a time limit; then an optional spin step that
// orients the tip frame along the shaft (Calibration/spin_calibration.h), with a flip; then accept
// or discard. Accepting emits the tip and the whole tip frame and, if a tool file is set for the
// tool, writes them into it. The calibration itself is nir::CalibratePivot / nir::CalibrateSpin.
// Poses come from a LatestPoseBuffer (polled on the GUI thread; only valid, new poses count) or are
// pushed with addPose().
#pragma once

#include <QMap>
#include <QVector>
#include <QWidget>

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "Calibration/pivot_calibration.h"
#include "Calibration/pose_input_filter.h"
#include "Calibration/spin_calibration.h"

class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QProgressBar;
class QPushButton;
class QSpinBox;
class QTimer;

namespace nir {

class LatestPoseBuffer;

// Writes the tip (and, when oriented, the tip frame's rotation as "tip_orientation"; otherwise that
// key is removed) into the tool file at path, whose tool must be named tool. Written to a temporary
// file first and renamed, so a failed write leaves the old file. Throws ToolFileError.
void WriteTipToToolFile(const std::string& path, const std::string& tool,
                        const Eigen::Isometry3d& tool_from_tip, bool oriented);

class PivotCalibrationWidget : public QWidget {
  Q_OBJECT

 public:
  enum class Stage {
    kIdle,
    kPivotCountdown,
    kPivotSampling,
    kPivotDone,   // a pivot result (or a failure, see lastError) to accept, discard or spin
    kSpinCountdown,
    kSpinSampling,
    kSpinDone,    // pivot and spin results
    kAccepted,
  };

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
  // Auto-stop: the pivot's mean tip distance (SlicerIGT's error) must be at or below this (mm).
  double targetError() const;
  void setTargetError(double mm);
  int spinTargetPoseCount() const;
  void setSpinTargetPoseCount(int count);
  double spinTargetError() const;  // IGSIO's spin error (unitless, sqrt(lambda / N))
  void setSpinTargetError(double error);
  int countdownSeconds() const;
  void setCountdownSeconds(int seconds);
  // Sampling ends here even if the targets were not met; then the calibration is computed with the
  // target error as a limit (refused with "error is too high" above it).
  double samplingLimitSeconds() const;
  void setSamplingLimitSeconds(double seconds);
  void setInputFilters(const PoseInputFilterOptions& pivot, const PoseInputFilterOptions& spin);
  // Minimum requirements passed to CalibratePivot (method is taken from the method box).
  void setPivotOptions(const PivotOptions& options);
  // The tool's definition file: accept() writes the result into it. Empty path: none.
  void setToolFile(const QString& tool, const QString& path);

  Stage stage() const { return stage_; }
  bool isCollecting() const;  // sampling (not counting down)
  bool isCountingDown() const;
  int collectedPoseCount() const;       // pivot poses kept
  int collectedSpinPoseCount() const;   // spin poses kept
  int skippedPoseCount() const { return skipped_; }  // by the input filter, this step
  const std::vector<Eigen::Isometry3d>& collectedPoses() const { return poses_; }
  // The last successful computation; empty after a failure, clear() or reject().
  const std::optional<PivotResult>& result() const { return result_; }
  const std::optional<SpinResult>& spinResult() const { return spin_result_; }
  // The tip frame: translation the pivot tip; rotation the spin's, identity without a spin.
  Eigen::Isometry3d toolFromTip() const;
  // The reason the last computation failed, empty if it did not, and its outcome code.
  QString lastError() const { return last_error_; }
  CalibrationOutcome lastOutcome() const { return last_outcome_; }

  // Named children, for tests and for embedding in .ui layouts.
  QComboBox* toolBox() const { return tool_box_; }
  QComboBox* methodBox() const { return method_box_; }
  QPushButton* collectButton() const { return collect_button_; }
  QPushButton* computeButton() const { return compute_button_; }
  QPushButton* spinButton() const { return spin_button_; }
  QPushButton* flipButton() const { return flip_button_; }
  QPushButton* acceptButton() const { return accept_button_; }
  QPushButton* rejectButton() const { return reject_button_; }  // "Discard"
  QProgressBar* progressBar() const { return progress_; }
  QLabel* statusLabel() const { return status_label_; }
  QLabel* rotationLabel() const { return rotation_label_; }
  QLabel* resultLabel() const { return result_label_; }
  QLabel* spinLabel() const { return spin_label_; }

 public slots:
  void startCollecting();   // pivot step: clears everything, then the countdown
  void stopCollecting();    // ends sampling (pivot or spin) and computes
  void startSpin();         // spin step, after a pivot result
  void addPose(const Eigen::Isometry3d& tracker_from_tool);
  bool compute();           // pivot, with the collected poses and the chosen method, no error limit
  void flipShaft();
  void accept();            // emits tipAccepted and tipTransformAccepted; writes the tool file
  void reject();            // discards
  void clear();

 signals:
  void collectionFinished();          // pivot sampling ended
  void resultReady();                 // a pivot result
  void spinFinished();                // spin sampling ended
  void spinResultReady();
  void calibrationFailed(const QString& reason);
  // tip_in_tool (mm, tool frame) of `tool`; rms_mm the pivot's RMS tip distance.
  void tipAccepted(const QString& tool, double x, double y, double z, double rms_mm);
  // The whole tip frame, 16 numbers row-major, p_tool = M * p_tip: oriented along the shaft when a
  // spin was done (its -Z from the tip toward the markers), identity rotation otherwise.
  void tipTransformAccepted(const QString& tool, const QVector<double>& tool_from_tip_row_major);
  void toolFileWritten(const QString& tool, const QString& path);
  void toolFileFailed(const QString& tool, const QString& reason);
  void rejected();

 private slots:
  void poll();
  void countdownTick();
  void samplingLimitReached();

 private:
  void beginCountdown(Stage countdown);
  void beginSampling();
  void finishPivot(bool limit_reached);
  void finishSpin(bool limit_reached);
  bool computeSpin(double max_error);
  void showPivotResult();
  void showSpinResult();
  void fail(const PivotCalibrationError& error);
  void updateState();

  const LatestPoseBuffer* buffer_ = nullptr;
  PivotOptions options_;
  PoseInputFilter pivot_filter_{PivotInputFilter()};
  PoseInputFilter spin_filter_{SpinInputFilter()};
  std::vector<Eigen::Isometry3d> poses_;
  std::vector<Eigen::Isometry3d> spin_poses_;
  int skipped_ = 0;
  std::uint64_t last_sequence_ = 0;
  Stage stage_ = Stage::kIdle;
  int countdown_remaining_ = 0;
  std::optional<PivotResult> result_;
  std::optional<SpinResult> spin_result_;
  QString result_tool_;
  QString last_error_;
  CalibrationOutcome last_outcome_ = CalibrationOutcome::kNotStarted;
  QMap<QString, QString> tool_files_;

  QComboBox* tool_box_;
  QComboBox* method_box_;
  QSpinBox* target_box_;
  QDoubleSpinBox* target_error_box_;
  QSpinBox* spin_target_box_;
  QDoubleSpinBox* spin_target_error_box_;
  QSpinBox* countdown_box_;
  QDoubleSpinBox* limit_box_;
  QPushButton* collect_button_;
  QPushButton* compute_button_;
  QPushButton* spin_button_;
  QPushButton* flip_button_;
  QPushButton* accept_button_;
  QPushButton* reject_button_;
  QProgressBar* progress_;
  QLabel* status_label_;
  QLabel* rotation_label_;
  QLabel* result_label_;
  QLabel* spin_label_;
  QTimer* timer_;
  QTimer* countdown_timer_;
  QTimer* limit_timer_;
};

}  // namespace nir
