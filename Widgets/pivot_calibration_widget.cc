// Pivot and spin calibration widget: collection, workflow and presentation only; the calibration
// itself is nir::CalibratePivot (Yaniv, "Which pivot calibration?", SPIE MI 2015; IGSIO's outlier
// removal and checks) and nir::CalibrateSpin (IGSIO vtkIGSIOSpinCalibrationAlgo). The workflow
// (countdown, auto-calibration at a target count and error, spin, flip) follows SlicerIGT's
// PivotCalibration/qSlicerPivotCalibrationModuleWidget.cxx and vtkSlicerPivotCalibrationLogic.cxx
// (AddToolToReferenceMatrix: compute once the target count is reached, stop when the error is at or
// below the target).
#include "pivot_calibration_widget.h"

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QSpinBox>
#include <QTimer>
#include <QVBoxLayout>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "Geometry/tool_definition.h"
#include "Tracking/latest_pose_buffer.h"

namespace nir {
namespace {

// Rotation measures cost O(n^2) in the poses: an even subsample keeps the live display cheap.
std::vector<Eigen::Isometry3d> Subsample(const std::vector<Eigen::Isometry3d>& poses,
                                         std::size_t at_most) {
  if (poses.size() <= at_most) return poses;
  std::vector<Eigen::Isometry3d> out;
  out.reserve(at_most);
  for (std::size_t i = 0; i < at_most; ++i) out.push_back(poses[i * poses.size() / at_most]);
  return out;
}

QString ErrorText(const PivotCalibrationError& e) {
  const std::string slicer = OutcomeMessage(e.outcome());
  return QString::fromStdString(slicer.empty() ? std::string(e.what())
                                               : slicer + " (" + e.what() + ")");
}

}  // namespace

void WriteTipToToolFile(const std::string& path, const std::string& tool,
                        const Eigen::Isometry3d& tool_from_tip, bool oriented) {
  ToolDefinition definition = LoadToolDefinition(path);
  if (definition.name != tool) {
    throw ToolFileError(path, "holds tool \"" + definition.name + "\", not \"" + tool + "\"");
  }
  definition.tip = tool_from_tip.translation();
  if (oriented) {
    definition.tip_orientation = tool_from_tip.linear();
  } else {
    definition.tip_orientation.reset();
  }
  // Validate what will be written (e.g. the 7-character limit for tools with a tip) before
  // replacing the file.
  ParseToolDefinition(ToolDefinitionToJson(definition), path);
  const std::string temporary = path + ".tmp";
  SaveToolDefinition(definition, temporary);
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  if (ec) {
    std::filesystem::remove(temporary, ec);
    throw ToolFileError(path, "cannot replace the tool file");
  }
}

PivotCalibrationWidget::PivotCalibrationWidget(QWidget* parent) : QWidget(parent) {
  tool_box_ = new QComboBox(this);
  tool_box_->setObjectName("toolBox");
  method_box_ = new QComboBox(this);
  method_box_->setObjectName("methodBox");
  for (PivotMethod m : {PivotMethod::kAlgebraicOneStep, PivotMethod::kAlgebraicTwoStep,
                        PivotMethod::kSphereFit, PivotMethod::kRansac,
                        PivotMethod::kIterativeThreeSigma})
    method_box_->addItem(QString::fromUtf8(ToString(m)), static_cast<int>(m));
  auto spin_box = [this](const char* name, int low, int high, int value) {
    auto* box = new QSpinBox(this);
    box->setObjectName(name);
    box->setRange(low, high);
    box->setValue(value);
    return box;
  };
  auto double_box = [this](const char* name, double high, int decimals, double value,
                           const QString& suffix) {
    auto* box = new QDoubleSpinBox(this);
    box->setObjectName(name);
    box->setRange(0.0, high);
    box->setDecimals(decimals);
    box->setValue(value);
    box->setSuffix(suffix);
    return box;
  };
  // SlicerIGT's defaults: 5 s countdown, 100 poses, 3 mm, spin 100 poses and 0.01.
  target_box_ = spin_box("targetPoseCount", 3, 10000, 100);
  target_error_box_ = double_box("targetError", 100.0, 3, 3.0, tr(" mm"));
  spin_target_box_ = spin_box("spinTargetPoseCount", 10, 10000, 100);
  spin_target_error_box_ = double_box("spinTargetError", 1.0, 4, 0.01, QString());
  countdown_box_ = spin_box("countdownSeconds", 0, 30, 5);
  countdown_box_->setSuffix(tr(" s"));
  limit_box_ = double_box("samplingLimit", 600.0, 1, 60.0, tr(" s"));
  collect_button_ = new QPushButton(tr("Start pivot"), this);
  collect_button_->setObjectName("collectButton");
  compute_button_ = new QPushButton(tr("Compute"), this);
  compute_button_->setObjectName("computeButton");
  spin_button_ = new QPushButton(tr("Start spin"), this);
  spin_button_->setObjectName("spinButton");
  flip_button_ = new QPushButton(tr("Flip shaft"), this);
  flip_button_->setObjectName("flipButton");
  accept_button_ = new QPushButton(tr("Accept"), this);
  accept_button_->setObjectName("acceptButton");
  reject_button_ = new QPushButton(tr("Discard"), this);
  reject_button_->setObjectName("rejectButton");
  progress_ = new QProgressBar(this);
  progress_->setObjectName("progressBar");
  auto label = [this](const char* name) {
    auto* l = new QLabel(this);
    l->setObjectName(name);
    l->setWordWrap(true);
    l->setTextInteractionFlags(Qt::TextSelectableByMouse);
    return l;
  };
  status_label_ = label("statusLabel");
  rotation_label_ = label("rotationLabel");
  result_label_ = label("resultLabel");
  spin_label_ = label("spinLabel");

  auto* form = new QFormLayout;
  form->addRow(tr("Tool"), tool_box_);
  form->addRow(tr("Method"), method_box_);
  form->addRow(tr("Countdown"), countdown_box_);
  auto* targets = new QGridLayout;
  targets->addWidget(new QLabel(tr("Pivot: stop at"), this), 0, 0);
  targets->addWidget(target_box_, 0, 1);
  targets->addWidget(new QLabel(tr("poses, mean error \u2264"), this), 0, 2);
  targets->addWidget(target_error_box_, 0, 3);
  targets->addWidget(new QLabel(tr("Spin: stop at"), this), 1, 0);
  targets->addWidget(spin_target_box_, 1, 1);
  targets->addWidget(new QLabel(tr("poses, error \u2264"), this), 1, 2);
  targets->addWidget(spin_target_error_box_, 1, 3);
  form->addRow(targets);
  form->addRow(tr("Time limit"), limit_box_);
  auto* buttons = new QHBoxLayout;
  for (QPushButton* b : {collect_button_, compute_button_, spin_button_, flip_button_,
                         accept_button_, reject_button_})
    buttons->addWidget(b);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(form);
  layout->addWidget(status_label_);
  layout->addWidget(progress_);
  layout->addWidget(rotation_label_);
  layout->addLayout(buttons);
  layout->addWidget(result_label_);
  layout->addWidget(spin_label_);

  timer_ = new QTimer(this);
  timer_->setInterval(10);
  connect(timer_, &QTimer::timeout, this, &PivotCalibrationWidget::poll);
  countdown_timer_ = new QTimer(this);
  countdown_timer_->setInterval(1000);  // SlicerIGT counts down in whole seconds
  connect(countdown_timer_, &QTimer::timeout, this, &PivotCalibrationWidget::countdownTick);
  limit_timer_ = new QTimer(this);
  limit_timer_->setSingleShot(true);
  connect(limit_timer_, &QTimer::timeout, this, &PivotCalibrationWidget::samplingLimitReached);

  connect(collect_button_, &QPushButton::clicked, this, [this] {
    if (stage_ == Stage::kIdle || stage_ == Stage::kPivotDone || stage_ == Stage::kSpinDone ||
        stage_ == Stage::kAccepted) {
      startCollecting();
    } else {
      stopCollecting();
    }
  });
  connect(compute_button_, &QPushButton::clicked, this, [this] { compute(); });
  connect(spin_button_, &QPushButton::clicked, this, [this] {
    if (stage_ == Stage::kSpinCountdown || stage_ == Stage::kSpinSampling) {
      stopCollecting();
    } else {
      startSpin();
    }
  });
  connect(flip_button_, &QPushButton::clicked, this, &PivotCalibrationWidget::flipShaft);
  connect(accept_button_, &QPushButton::clicked, this, &PivotCalibrationWidget::accept);
  connect(reject_button_, &QPushButton::clicked, this, &PivotCalibrationWidget::reject);
  connect(target_box_, QOverload<int>::of(&QSpinBox::valueChanged), this, [this] { updateState(); });
  connect(spin_target_box_, QOverload<int>::of(&QSpinBox::valueChanged), this,
          [this] { updateState(); });
  connect(tool_box_, &QComboBox::currentTextChanged, this, [this] {
    // Poses of one tool never calibrate another.
    if (!poses_.empty() && !isCollecting() && !isCountingDown()) clear();
    updateState();
  });
  updateState();
}

PivotCalibrationWidget::~PivotCalibrationWidget() = default;

void PivotCalibrationWidget::setPoseBuffer(const LatestPoseBuffer* buffer) {
  buffer_ = buffer;
  last_sequence_ = 0;
  if (buffer_ && isCollecting()) timer_->start();
  if (!buffer_) timer_->stop();
  updateState();
}

void PivotCalibrationWidget::setToolNames(const QStringList& names) {
  const QString current = toolName();
  tool_box_->clear();
  tool_box_->addItems(names);
  if (names.contains(current)) tool_box_->setCurrentText(current);
  updateState();
}

QString PivotCalibrationWidget::toolName() const { return tool_box_->currentText(); }
void PivotCalibrationWidget::setToolName(const QString& name) { tool_box_->setCurrentText(name); }

PivotMethod PivotCalibrationWidget::method() const {
  return static_cast<PivotMethod>(method_box_->currentData().toInt());
}

void PivotCalibrationWidget::setMethod(PivotMethod method) {
  method_box_->setCurrentIndex(method_box_->findData(static_cast<int>(method)));
}

int PivotCalibrationWidget::targetPoseCount() const { return target_box_->value(); }
void PivotCalibrationWidget::setTargetPoseCount(int count) { target_box_->setValue(count); }
double PivotCalibrationWidget::targetError() const { return target_error_box_->value(); }
void PivotCalibrationWidget::setTargetError(double mm) { target_error_box_->setValue(mm); }
int PivotCalibrationWidget::spinTargetPoseCount() const { return spin_target_box_->value(); }
void PivotCalibrationWidget::setSpinTargetPoseCount(int count) { spin_target_box_->setValue(count); }
double PivotCalibrationWidget::spinTargetError() const { return spin_target_error_box_->value(); }
void PivotCalibrationWidget::setSpinTargetError(double e) { spin_target_error_box_->setValue(e); }
int PivotCalibrationWidget::countdownSeconds() const { return countdown_box_->value(); }
void PivotCalibrationWidget::setCountdownSeconds(int s) { countdown_box_->setValue(s); }
double PivotCalibrationWidget::samplingLimitSeconds() const { return limit_box_->value(); }
void PivotCalibrationWidget::setSamplingLimitSeconds(double s) { limit_box_->setValue(s); }

void PivotCalibrationWidget::setInputFilters(const PoseInputFilterOptions& pivot,
                                             const PoseInputFilterOptions& spin) {
  pivot_filter_ = PoseInputFilter(pivot);
  spin_filter_ = PoseInputFilter(spin);
}

void PivotCalibrationWidget::setPivotOptions(const PivotOptions& options) { options_ = options; }

void PivotCalibrationWidget::setToolFile(const QString& tool, const QString& path) {
  if (path.isEmpty())
    tool_files_.remove(tool);
  else
    tool_files_[tool] = path;
}

bool PivotCalibrationWidget::isCollecting() const {
  return stage_ == Stage::kPivotSampling || stage_ == Stage::kSpinSampling;
}
bool PivotCalibrationWidget::isCountingDown() const {
  return stage_ == Stage::kPivotCountdown || stage_ == Stage::kSpinCountdown;
}
int PivotCalibrationWidget::collectedPoseCount() const { return static_cast<int>(poses_.size()); }
int PivotCalibrationWidget::collectedSpinPoseCount() const {
  return static_cast<int>(spin_poses_.size());
}

Eigen::Isometry3d PivotCalibrationWidget::toolFromTip() const {
  Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();
  if (spin_result_) frame = spin_result_->tool_from_tip;
  if (result_) frame.translation() = result_->tip_in_tool;
  return frame;
}

void PivotCalibrationWidget::startCollecting() {
  clear();
  result_tool_ = toolName();
  beginCountdown(Stage::kPivotCountdown);
}

void PivotCalibrationWidget::startSpin() {
  if (!result_ || isCollecting() || isCountingDown()) return;
  spin_poses_.clear();
  spin_result_.reset();
  spin_label_->clear();
  last_error_.clear();
  beginCountdown(Stage::kSpinCountdown);
}

void PivotCalibrationWidget::beginCountdown(Stage countdown) {
  stage_ = countdown;
  countdown_remaining_ = countdownSeconds();
  if (countdown_remaining_ <= 0) {
    beginSampling();
    return;
  }
  countdown_timer_->start();
  updateState();
}

void PivotCalibrationWidget::countdownTick() {
  if (!isCountingDown()) {
    countdown_timer_->stop();
    return;
  }
  if (--countdown_remaining_ <= 0) {
    countdown_timer_->stop();
    beginSampling();
    return;
  }
  updateState();
}

void PivotCalibrationWidget::beginSampling() {
  stage_ = stage_ == Stage::kSpinCountdown ? Stage::kSpinSampling : Stage::kPivotSampling;
  skipped_ = 0;
  if (stage_ == Stage::kPivotSampling)
    pivot_filter_.Reset();
  else
    spin_filter_.Reset();
  // Only poses reported after sampling starts: the tool may have been elsewhere before.
  last_sequence_ = buffer_ ? buffer_->Latest().sequence : 0;
  if (buffer_) timer_->start();
  limit_timer_->start(static_cast<int>(samplingLimitSeconds() * 1000.0));
  updateState();
}

void PivotCalibrationWidget::stopCollecting() {
  countdown_timer_->stop();
  if (stage_ == Stage::kPivotCountdown) {
    stage_ = Stage::kIdle;
    updateState();
  } else if (stage_ == Stage::kSpinCountdown) {
    stage_ = Stage::kPivotDone;
    updateState();
  } else if (stage_ == Stage::kPivotSampling) {
    finishPivot(/*limit_reached=*/false);
  } else if (stage_ == Stage::kSpinSampling) {
    finishSpin(/*limit_reached=*/false);
  }
}

void PivotCalibrationWidget::samplingLimitReached() {
  if (stage_ == Stage::kPivotSampling) finishPivot(true);
  if (stage_ == Stage::kSpinSampling) finishSpin(true);
}

void PivotCalibrationWidget::poll() {
  if (!isCollecting() || buffer_ == nullptr) return;
  const PoseSnapshot snapshot = buffer_->Latest();
  const ToolPoseStatus* tool = snapshot.Find(toolName().toStdString());
  if (tool == nullptr || !tool->valid || tool->last_visible_sequence <= last_sequence_) return;
  last_sequence_ = tool->last_visible_sequence;
  addPose(tool->pose.tracker_from_tool);
}

void PivotCalibrationWidget::addPose(const Eigen::Isometry3d& tracker_from_tool) {
  if (stage_ == Stage::kPivotSampling) {
    if (!pivot_filter_.Offer(tracker_from_tool)) {
      ++skipped_;
      return;
    }
    poses_.push_back(tracker_from_tool);
    // SlicerIGT's auto-calibration: from the target count on, compute with every pose and stop
    // once the error is at or below the target.
    if (collectedPoseCount() >= targetPoseCount()) {
      PivotOptions options = options_;
      options.method = method();
      try {
        const PivotResult candidate = CalibratePivot(poses_, options);
        if (candidate.mean_distance_mm <= targetError()) {
          finishPivot(false);
          return;
        }
        last_outcome_ = CalibrationOutcome::kHighError;
        last_error_ = tr("mean error %1 mm above the %2 mm target: keep pivoting")
                          .arg(candidate.mean_distance_mm, 0, 'f', 3)
                          .arg(targetError(), 0, 'f', 3);
      } catch (const PivotCalibrationError& e) {
        last_outcome_ = e.outcome();
        last_error_ = ErrorText(e);
      }
    }
    updateState();
  } else if (stage_ == Stage::kSpinSampling) {
    if (!spin_filter_.Offer(tracker_from_tool)) {
      ++skipped_;
      return;
    }
    spin_poses_.push_back(tracker_from_tool);
    if (collectedSpinPoseCount() >= spinTargetPoseCount()) {
      try {
        const SpinResult candidate = CalibrateSpin(spin_poses_, {}, result_->tip_in_tool);
        if (candidate.error <= spinTargetError()) {
          finishSpin(false);
          return;
        }
        last_outcome_ = CalibrationOutcome::kHighError;
        last_error_ = tr("spin error %1 above the %2 target: keep spinning")
                          .arg(candidate.error, 0, 'f', 4)
                          .arg(spinTargetError(), 0, 'f', 4);
      } catch (const PivotCalibrationError& e) {
        last_outcome_ = e.outcome();
        last_error_ = ErrorText(e);
      }
    }
    updateState();
  }
}

void PivotCalibrationWidget::finishPivot(bool limit_reached) {
  timer_->stop();
  limit_timer_->stop();
  stage_ = Stage::kPivotDone;
  // At the time limit the target error is a limit (SlicerIGT's MaximumCalibrationErrorMm during
  // auto-calibration); stopped by the user or by the targets, the result is shown as it is.
  PivotOptions options = options_;
  options.method = method();
  if (limit_reached) options.max_error_mm = targetError();
  result_.reset();
  try {
    result_ = CalibratePivot(poses_, options);
    last_error_.clear();
    last_outcome_ = CalibrationOutcome::kSuccess;
  } catch (const PivotCalibrationError& e) {
    fail(e);
  }
  emit collectionFinished();
  showPivotResult();
  updateState();
  if (result_) emit resultReady();
}

void PivotCalibrationWidget::finishSpin(bool limit_reached) {
  timer_->stop();
  limit_timer_->stop();
  stage_ = Stage::kPivotDone;
  if (computeSpin(limit_reached ? spinTargetError() : -1.0)) stage_ = Stage::kSpinDone;
  emit spinFinished();
  updateState();
  if (spin_result_) emit spinResultReady();
}

bool PivotCalibrationWidget::computeSpin(double max_error) {
  spin_result_.reset();
  SpinOptions options;
  options.max_error = max_error;
  try {
    spin_result_ = CalibrateSpin(spin_poses_, options, result_->tip_in_tool);
    last_error_.clear();
    last_outcome_ = CalibrationOutcome::kSuccess;
  } catch (const PivotCalibrationError& e) {
    fail(e);
  }
  showSpinResult();
  return spin_result_.has_value();
}

bool PivotCalibrationWidget::compute() {
  if (isCollecting() || isCountingDown()) return false;
  PivotOptions options = options_;
  options.method = method();
  result_.reset();
  spin_result_.reset();
  spin_label_->clear();
  try {
    result_ = CalibratePivot(poses_, options);
    result_tool_ = toolName();
    last_error_.clear();
    last_outcome_ = CalibrationOutcome::kSuccess;
  } catch (const PivotCalibrationError& e) {
    fail(e);
  } catch (const std::exception& e) {
    last_outcome_ = CalibrationOutcome::kFailed;
    last_error_ = QString::fromStdString(e.what());
    emit calibrationFailed(last_error_);
  }
  stage_ = poses_.empty() ? Stage::kIdle : Stage::kPivotDone;
  showPivotResult();
  updateState();
  if (result_) emit resultReady();
  return result_.has_value();
}

void PivotCalibrationWidget::fail(const PivotCalibrationError& error) {
  last_outcome_ = error.outcome();
  last_error_ = ErrorText(error);
  emit calibrationFailed(last_error_);
}

void PivotCalibrationWidget::showPivotResult() {
  if (!result_) {
    result_label_->setText(tr("Calibration failed: %1").arg(last_error_));
    return;
  }
  const Eigen::Vector3d& tip = result_->tip_in_tool;
  result_label_->setText(
      tr("%1: tip %2, %3, %4 mm (tool frame), %5 of %6 poses (%7).\n"
         "Error: RMS over 3N coordinates %8 mm (scikit-surgerycalibration); RMS tip distance %9 "
         "mm, max %10 mm; mean tip distance %11 mm (SlicerIGT).")
          .arg(result_tool_)
          .arg(tip.x(), 0, 'f', 2)
          .arg(tip.y(), 0, 'f', 2)
          .arg(tip.z(), 0, 'f', 2)
          .arg(result_->poses_used)
          .arg(result_->poses_given)
          .arg(QString::fromUtf8(ToString(result_->method)))
          .arg(result_->rms_coordinate_mm, 0, 'f', 3)
          .arg(result_->rms_distance_mm, 0, 'f', 3)
          .arg(result_->max_mm, 0, 'f', 3)
          .arg(result_->mean_distance_mm, 0, 'f', 3));
}

void PivotCalibrationWidget::showSpinResult() {
  if (!spin_result_) {
    spin_label_->setText(tr("Spin calibration failed: %1").arg(last_error_));
    return;
  }
  const Eigen::Vector3d& shaft = spin_result_->shaft_in_tool;
  spin_label_->setText(tr("Shaft (tool frame, tip toward markers) %1, %2, %3; spin error %4 "
                          "(%5 deg), %6 poses")
                           .arg(shaft.x(), 0, 'f', 4)
                           .arg(shaft.y(), 0, 'f', 4)
                           .arg(shaft.z(), 0, 'f', 4)
                           .arg(spin_result_->error, 0, 'f', 4)
                           .arg(spin_result_->error_deg, 0, 'f', 2)
                           .arg(spin_result_->poses_used));
}

void PivotCalibrationWidget::flipShaft() {
  if (!spin_result_) return;
  spin_result_->tool_from_tip = FlipShaftDirection(spin_result_->tool_from_tip);
  spin_result_->shaft_in_tool = spin_result_->tool_from_tip.linear() * Eigen::Vector3d(0, 0, -1);
  showSpinResult();
}

void PivotCalibrationWidget::accept() {
  if (!result_ || isCollecting() || isCountingDown()) return;
  const Eigen::Vector3d tip = result_->tip_in_tool;
  const double rms = result_->rms_mm;
  const QString tool = result_tool_;
  const Eigen::Isometry3d frame = toolFromTip();
  QVector<double> row_major;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) row_major.push_back(frame.matrix()(r, c));
  stage_ = Stage::kAccepted;
  status_label_->setText(tr("Accepted"));
  emit tipAccepted(tool, tip.x(), tip.y(), tip.z(), rms);
  emit tipTransformAccepted(tool, row_major);
  const QString path = tool_files_.value(tool);
  if (!path.isEmpty()) {
    try {
      WriteTipToToolFile(path.toStdString(), tool.toStdString(), frame, spin_result_.has_value());
      status_label_->setText(tr("Accepted and written to %1").arg(path));
      emit toolFileWritten(tool, path);
    } catch (const std::exception& e) {
      const QString reason = QString::fromStdString(e.what());
      status_label_->setText(tr("Accepted, but the tool file was not written: %1").arg(reason));
      emit toolFileFailed(tool, reason);
    }
  }
  updateState();
}

void PivotCalibrationWidget::reject() {
  clear();
  emit rejected();
}

void PivotCalibrationWidget::clear() {
  timer_->stop();
  countdown_timer_->stop();
  limit_timer_->stop();
  stage_ = Stage::kIdle;
  poses_.clear();
  spin_poses_.clear();
  skipped_ = 0;
  result_.reset();
  spin_result_.reset();
  last_error_.clear();
  last_outcome_ = CalibrationOutcome::kNotStarted;
  result_label_->clear();
  spin_label_->clear();
  updateState();
}

void PivotCalibrationWidget::updateState() {
  const bool spinning = stage_ == Stage::kSpinCountdown || stage_ == Stage::kSpinSampling;
  const int target = spinning ? spinTargetPoseCount() : targetPoseCount();
  const int count = spinning ? collectedSpinPoseCount() : collectedPoseCount();
  progress_->setRange(0, target);
  progress_->setValue(std::min(count, target));
  const auto& shown = spinning ? spin_poses_ : poses_;
  if (shown.size() >= 2) {
    const auto sample = Subsample(shown, 100);
    rotation_label_->setText(
        tr("Rotation range %1 deg, %2 deg from the first pose, weakest direction %3 deg")
            .arg(RotationRangeDeg(sample), 0, 'f', 1)
            .arg(MaxOrientationDifferenceFromFirstDeg(sample), 0, 'f', 1)
            .arg(WeakestRotationSpreadDeg(sample), 0, 'f', 1));
  } else {
    rotation_label_->setText(tr("Rotation range: -"));
  }
  QString status;
  switch (stage_) {
    case Stage::kIdle:
      status = tr("Place the tip in the divot and press Start pivot");
      break;
    case Stage::kPivotCountdown:
      status = tr("Pivot sampling starts in %1 s").arg(countdown_remaining_);
      break;
    case Stage::kSpinCountdown:
      status = tr("Spin sampling starts in %1 s").arg(countdown_remaining_);
      break;
    case Stage::kPivotSampling:
    case Stage::kSpinSampling:
      status = tr("%1: %2 of %3 poses, %4 skipped (too close to the last)")
                   .arg(spinning ? tr("Spinning about the shaft") : tr("Pivoting about the tip"))
                   .arg(count)
                   .arg(target)
                   .arg(skipped_);
      if (!last_error_.isEmpty()) status += QStringLiteral("; ") + last_error_;
      break;
    case Stage::kPivotDone:
      status = result_ ? tr("Pivot done: spin the tool about its shaft (Start spin), or accept")
                       : tr("Pivot failed: start again or discard");
      break;
    case Stage::kSpinDone:
      status = tr("Pivot and spin done: accept, flip the shaft or discard");
      break;
    case Stage::kAccepted:
      status = status_label_->text();
      break;
  }
  status_label_->setText(status);
  const bool busy = isCollecting() || isCountingDown();
  collect_button_->setText(stage_ == Stage::kPivotCountdown || stage_ == Stage::kPivotSampling
                               ? tr("Stop")
                               : tr("Start pivot"));
  collect_button_->setEnabled((stage_ == Stage::kPivotCountdown || stage_ == Stage::kPivotSampling) ||
                              (!busy && !toolName().isEmpty()));
  spin_button_->setText(spinning ? tr("Stop spin") : tr("Start spin"));
  spin_button_->setEnabled(spinning || (!busy && result_.has_value() && stage_ != Stage::kAccepted));
  compute_button_->setEnabled(!busy && poses_.size() >= 3 && stage_ != Stage::kAccepted);
  flip_button_->setEnabled(!busy && spin_result_.has_value() && stage_ != Stage::kAccepted);
  accept_button_->setEnabled(!busy && result_.has_value() && stage_ != Stage::kAccepted);
  reject_button_->setEnabled(!busy && (result_.has_value() || !poses_.empty()));
  method_box_->setEnabled(!busy);
  tool_box_->setEnabled(!busy);
}

}  // namespace nir
