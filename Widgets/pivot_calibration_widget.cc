// Pivot calibration widget: collection and presentation only; the calibration itself is
// nir::CalibratePivot (Yaniv, "Which pivot calibration?", SPIE MI 2015).
#include "pivot_calibration_widget.h"

#include <QComboBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QSpinBox>
#include <QTimer>
#include <QVBoxLayout>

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

}  // namespace

PivotCalibrationWidget::PivotCalibrationWidget(QWidget* parent) : QWidget(parent) {
  tool_box_ = new QComboBox(this);
  tool_box_->setObjectName("toolBox");
  method_box_ = new QComboBox(this);
  method_box_->setObjectName("methodBox");
  for (PivotMethod m : {PivotMethod::kAlgebraicOneStep, PivotMethod::kAlgebraicTwoStep,
                        PivotMethod::kSphereFit, PivotMethod::kRansac})
    method_box_->addItem(QString::fromUtf8(ToString(m)), static_cast<int>(m));
  target_box_ = new QSpinBox(this);
  target_box_->setObjectName("targetPoseCount");
  target_box_->setRange(3, 10000);
  target_box_->setValue(200);
  collect_button_ = new QPushButton(tr("Start collecting"), this);
  collect_button_->setObjectName("collectButton");
  compute_button_ = new QPushButton(tr("Compute"), this);
  compute_button_->setObjectName("computeButton");
  accept_button_ = new QPushButton(tr("Accept"), this);
  accept_button_->setObjectName("acceptButton");
  reject_button_ = new QPushButton(tr("Reject"), this);
  reject_button_->setObjectName("rejectButton");
  progress_ = new QProgressBar(this);
  progress_->setObjectName("progressBar");
  rotation_label_ = new QLabel(this);
  rotation_label_->setObjectName("rotationLabel");
  result_label_ = new QLabel(this);
  result_label_->setObjectName("resultLabel");
  result_label_->setWordWrap(true);
  result_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);

  auto* form = new QFormLayout;
  form->addRow(tr("Tool"), tool_box_);
  form->addRow(tr("Method"), method_box_);
  form->addRow(tr("Poses"), target_box_);
  auto* buttons = new QHBoxLayout;
  buttons->addWidget(collect_button_);
  buttons->addWidget(compute_button_);
  buttons->addWidget(accept_button_);
  buttons->addWidget(reject_button_);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(form);
  layout->addWidget(progress_);
  layout->addWidget(rotation_label_);
  layout->addLayout(buttons);
  layout->addWidget(result_label_);

  timer_ = new QTimer(this);
  timer_->setInterval(10);
  connect(timer_, &QTimer::timeout, this, &PivotCalibrationWidget::poll);
  connect(collect_button_, &QPushButton::clicked, this,
          [this] { collecting_ ? stopCollecting() : startCollecting(); });
  connect(compute_button_, &QPushButton::clicked, this, [this] { compute(); });
  connect(accept_button_, &QPushButton::clicked, this, &PivotCalibrationWidget::accept);
  connect(reject_button_, &QPushButton::clicked, this, &PivotCalibrationWidget::reject);
  connect(target_box_, QOverload<int>::of(&QSpinBox::valueChanged), this, [this] { updateState(); });
  connect(tool_box_, &QComboBox::currentTextChanged, this, [this] {
    // Poses of one tool never calibrate another.
    if (!poses_.empty() && !collecting_) clear();
  });
  updateState();
}

PivotCalibrationWidget::~PivotCalibrationWidget() = default;

void PivotCalibrationWidget::setPoseBuffer(const LatestPoseBuffer* buffer) {
  buffer_ = buffer;
  last_sequence_ = 0;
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
void PivotCalibrationWidget::setPivotOptions(const PivotOptions& options) { options_ = options; }
bool PivotCalibrationWidget::isCollecting() const { return collecting_; }
int PivotCalibrationWidget::collectedPoseCount() const { return static_cast<int>(poses_.size()); }

void PivotCalibrationWidget::startCollecting() {
  poses_.clear();
  result_.reset();
  last_error_.clear();
  result_label_->clear();
  // Only poses reported after the start count: the tool may have been elsewhere before.
  last_sequence_ = buffer_ ? buffer_->Latest().sequence : 0;
  collecting_ = true;
  if (buffer_) timer_->start();
  updateState();
}

void PivotCalibrationWidget::stopCollecting() {
  if (!collecting_) return;
  collecting_ = false;
  timer_->stop();
  updateState();
  emit collectionFinished();
}

void PivotCalibrationWidget::poll() {
  if (!collecting_ || buffer_ == nullptr) return;
  const PoseSnapshot snapshot = buffer_->Latest();
  const ToolPoseStatus* tool = snapshot.Find(toolName().toStdString());
  if (tool == nullptr || !tool->valid || tool->last_visible_sequence <= last_sequence_) return;
  last_sequence_ = tool->last_visible_sequence;
  addPose(tool->pose.tracker_from_tool);
}

void PivotCalibrationWidget::addPose(const Eigen::Isometry3d& tracker_from_tool) {
  if (!collecting_) return;
  poses_.push_back(tracker_from_tool);
  if (collectedPoseCount() >= targetPoseCount()) {
    stopCollecting();
    compute();
    return;
  }
  updateState();
}

bool PivotCalibrationWidget::compute() {
  result_.reset();
  last_error_.clear();
  PivotOptions options = options_;
  options.method = method();
  try {
    result_ = CalibratePivot(poses_, options);
    result_tool_ = toolName();
  } catch (const PivotCalibrationError& e) {
    last_error_ = QString::fromStdString(e.what());
  } catch (const std::exception& e) {
    last_error_ = QString::fromStdString(e.what());
  }
  if (result_) {
    const Eigen::Vector3d& tip = result_->tip_in_tool;
    result_label_->setText(
        tr("%1: tip %2, %3, %4 mm (tool frame); pivot RMS %5 mm, max %6 mm; %7 of %8 poses (%9)")
            .arg(result_tool_)
            .arg(tip.x(), 0, 'f', 2)
            .arg(tip.y(), 0, 'f', 2)
            .arg(tip.z(), 0, 'f', 2)
            .arg(result_->rms_mm, 0, 'f', 3)
            .arg(result_->max_mm, 0, 'f', 3)
            .arg(result_->poses_used)
            .arg(result_->poses_given)
            .arg(QString::fromUtf8(ToString(result_->method))));
  } else {
    result_label_->setText(tr("Calibration failed: %1").arg(last_error_));
  }
  updateState();
  if (result_)
    emit resultReady();
  else
    emit calibrationFailed(last_error_);
  return result_.has_value();
}

void PivotCalibrationWidget::accept() {
  if (!result_) return;
  const Eigen::Vector3d tip = result_->tip_in_tool;
  const double rms = result_->rms_mm;
  const QString tool = result_tool_;
  result_label_->setText(result_label_->text() + tr(" - accepted"));
  emit tipAccepted(tool, tip.x(), tip.y(), tip.z(), rms);
  accept_button_->setEnabled(false);
}

void PivotCalibrationWidget::reject() {
  clear();
  emit rejected();
}

void PivotCalibrationWidget::clear() {
  collecting_ = false;
  timer_->stop();
  poses_.clear();
  result_.reset();
  last_error_.clear();
  result_label_->clear();
  updateState();
}

void PivotCalibrationWidget::updateState() {
  progress_->setRange(0, targetPoseCount());
  progress_->setValue(std::min(collectedPoseCount(), targetPoseCount()));
  if (poses_.size() >= 2) {
    const auto sample = Subsample(poses_, 100);
    rotation_label_->setText(tr("Rotation range %1 deg, weakest direction %2 deg")
                                 .arg(RotationRangeDeg(sample), 0, 'f', 1)
                                 .arg(WeakestRotationSpreadDeg(sample), 0, 'f', 1));
  } else {
    rotation_label_->setText(tr("Rotation range: -"));
  }
  collect_button_->setText(collecting_ ? tr("Stop") : tr("Start collecting"));
  collect_button_->setEnabled(collecting_ || (!toolName().isEmpty()));
  compute_button_->setEnabled(!collecting_ && poses_.size() >= 3);
  accept_button_->setEnabled(!collecting_ && result_.has_value());
  reject_button_->setEnabled(!collecting_ && (result_.has_value() || !poses_.empty()));
}

}  // namespace nir
