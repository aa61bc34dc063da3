/*==============================================================================

  NIRTracker: near-infrared stereo optical tracker, Slicer loadable module.

==============================================================================*/

// Qt includes
#include <QMetaMethod>
#include <QSettings>
#include <QTableWidgetItem>
#include <QTimer>

// Slicer includes
#include "qSlicerNIRTrackerModuleWidget.h"
#include "ui_qSlicerNIRTrackerModuleWidget.h"

// NIRTracker Logic includes
#include "vtkSlicerNIRTrackerLogic.h"

// NIRTracker widgets (Widgets/, tested without Slicer)
#include "pivot_calibration_widget.h"

// STD includes
#include <array>

namespace
{
enum Source
{
  SourceSimulator = 0,
  SourceSequence = 1,
  SourceCameras = 2
};
enum Column
{
  ColumnTool = 0,
  ColumnVisible,
  ColumnFre,
  ColumnTipError,
  ColumnMarkers,
  ColumnReason
};
// QSettings keys: Slicer keeps one settings file per user; modules prefix their keys.
const char* const kSettingsGroup = "NIRTracker";
} // namespace

//-----------------------------------------------------------------------------
class qSlicerNIRTrackerModuleWidgetPrivate : public Ui_qSlicerNIRTrackerModuleWidget
{
public:
  vtkSlicerNIRTrackerLogic* logic() const;
  void loadSettings();
  void saveSettings() const;

  qSlicerNIRTrackerModuleWidget* q_ptr = nullptr;
  QTimer StateTimer;
  QTimer RateTimer;
  // The pivot widget also reports the full tool_from_tip (tipTransformAccepted): then the (x, y, z)
  // signal only labels the result.
  bool HasTipTransformSignal = false;
};

//-----------------------------------------------------------------------------
vtkSlicerNIRTrackerLogic* qSlicerNIRTrackerModuleWidgetPrivate::logic() const
{
  return vtkSlicerNIRTrackerLogic::SafeDownCast(this->q_ptr->logic());
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModuleWidgetPrivate::loadSettings()
{
  QSettings settings;
  settings.beginGroup(kSettingsGroup);
  this->SourceComboBox->setCurrentIndex(settings.value("Source", SourceSimulator).toInt());
  this->ScenePathLineEdit->setCurrentPath(settings.value("SceneFile").toString());
  this->SequencePathLineEdit->setCurrentPath(settings.value("SequenceFolder").toString());
  this->CamerasLineEdit->setText(settings.value("Cameras").toString());
  this->RigPathLineEdit->setCurrentPath(settings.value("RigFile").toString());
  this->ToolsPathLineEdit->setCurrentPath(settings.value("ToolsFolder").toString());
  this->ReferenceLineEdit->setText(settings.value("ReferenceTool").toString());
  this->OpenIGTLinkCheckBox->setChecked(settings.value("OpenIGTLinkServer", false).toBool());
  this->OpenIGTLinkPortSpinBox->setValue(settings.value("OpenIGTLinkPort", 18944).toInt());
  const int refine = this->RefineComboBox->findText(settings.value("Refine", "ask").toString());
  this->RefineComboBox->setCurrentIndex(refine >= 0 ? refine : 0);
  settings.endGroup();
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModuleWidgetPrivate::saveSettings() const
{
  QSettings settings;
  settings.beginGroup(kSettingsGroup);
  settings.setValue("Source", this->SourceComboBox->currentIndex());
  settings.setValue("SceneFile", this->ScenePathLineEdit->currentPath());
  settings.setValue("SequenceFolder", this->SequencePathLineEdit->currentPath());
  settings.setValue("Cameras", this->CamerasLineEdit->text());
  settings.setValue("RigFile", this->RigPathLineEdit->currentPath());
  settings.setValue("ToolsFolder", this->ToolsPathLineEdit->currentPath());
  settings.setValue("ReferenceTool", this->ReferenceLineEdit->text());
  settings.setValue("OpenIGTLinkServer", this->OpenIGTLinkCheckBox->isChecked());
  settings.setValue("OpenIGTLinkPort", this->OpenIGTLinkPortSpinBox->value());
  settings.setValue("Refine", this->RefineComboBox->currentText());
  settings.endGroup();
}

//-----------------------------------------------------------------------------
qSlicerNIRTrackerModuleWidget::qSlicerNIRTrackerModuleWidget(QWidget* _parent)
  : Superclass(_parent)
  , d_ptr(new qSlicerNIRTrackerModuleWidgetPrivate)
{
  Q_D(qSlicerNIRTrackerModuleWidget);
  d->q_ptr = this;
}

//-----------------------------------------------------------------------------
qSlicerNIRTrackerModuleWidget::~qSlicerNIRTrackerModuleWidget()
{
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModuleWidget::setup()
{
  Q_D(qSlicerNIRTrackerModuleWidget);
  d->setupUi(this);
  this->Superclass::setup();
  d->loadSettings();

  connect(d->StartButton, SIGNAL(clicked()), this, SLOT(startTracking()));
  connect(d->StopButton, SIGNAL(clicked()), this, SLOT(stopTracking()));
  connect(d->SaveTipButton, SIGNAL(clicked()), this, SLOT(saveTipToToolFile()));
  connect(d->AcceptRigButton, SIGNAL(clicked()), this, SLOT(acceptRig()));
  connect(d->ApplyRigRefinementButton, SIGNAL(clicked()), this, SLOT(applyRigRefinement()));
  connect(d->LearnToolButton, SIGNAL(clicked()), this, SLOT(startLearningTool()));
  connect(d->CancelLearnToolButton, SIGNAL(clicked()), this, SLOT(cancelLearningTool()));
  connect(d->SaveLearnedToolButton, SIGNAL(clicked()), this, SLOT(saveLearnedTool()));
  connect(d->SourceComboBox, SIGNAL(currentIndexChanged(int)), this, SLOT(updateSourceRows()));
  connect(d->PivotCalibrationWidget, SIGNAL(tipAccepted(QString, double, double, double, double)),
          this, SLOT(onTipAccepted(QString, double, double, double, double)));
  // The full tip frame (oriented along the shaft after a spin calibration) sets <Tool>TipTo<Tool>.
  d->HasTipTransformSignal =
    connect(d->PivotCalibrationWidget, SIGNAL(tipTransformAccepted(QString, QVector<double>)),
            this, SLOT(onTipTransformAccepted(QString, QVector<double>)));

  vtkSlicerNIRTrackerLogic* logic = d->logic();
  if (logic)
  {
    // Read on the main thread; the buffer lives as long as the logic.
    d->PivotCalibrationWidget->setPoseBuffer(logic->GetPoseBuffer());
  }
  d->StateTimer.setInterval(250);
  connect(&d->StateTimer, SIGNAL(timeout()), this, SLOT(updateGUIFromLogic()));
  d->StateTimer.start();
  d->RateTimer.setInterval(1000);
  connect(&d->RateTimer, SIGNAL(timeout()), this, SLOT(updateRate()));
  d->RateTimer.start();
  this->updateSourceRows();
  this->updateGUIFromLogic();
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModuleWidget::updateSourceRows()
{
  Q_D(qSlicerNIRTrackerModuleWidget);
  const int source = d->SourceComboBox->currentIndex();
  d->SceneLabel->setVisible(source == SourceSimulator);
  d->ScenePathLineEdit->setVisible(source == SourceSimulator);
  d->SequenceLabel->setVisible(source == SourceSequence);
  d->SequencePathLineEdit->setVisible(source == SourceSequence);
  d->CamerasLabel->setVisible(source == SourceCameras);
  d->CamerasLineEdit->setVisible(source == SourceCameras);
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModuleWidget::startTracking()
{
  Q_D(qSlicerNIRTrackerModuleWidget);
  vtkSlicerNIRTrackerLogic* logic = d->logic();
  if (!logic)
  {
    return;
  }
  d->saveSettings();
  // Only the fields of the chosen source are filled; nir::OpenRun (via the logic) applies the same
  // defaults and refusals as `nirtrack serve`.
  vtkSlicerNIRTrackerLogic::TrackerSettings settings;
  settings.RigFile = d->RigPathLineEdit->currentPath().toStdString();
  const QString tools = d->ToolsPathLineEdit->currentPath();
  if (!tools.isEmpty())
  {
    settings.ToolFiles.push_back(tools.toStdString());
  }
  switch (d->SourceComboBox->currentIndex())
  {
    case SourceSequence:
      settings.InputSequence = d->SequencePathLineEdit->currentPath().toStdString();
      if (settings.InputSequence.empty())
      {
        d->StatusLabel->setText(tr("Cannot start: choose a sequence folder"));
        return;
      }
      break;
    case SourceCameras:
    {
      const QStringList ids = d->CamerasLineEdit->text().split(',', QString::SkipEmptyParts);
      if (ids.size() != 2)
      {
        d->StatusLabel->setText(tr("Cannot start: give two cameras as LEFT,RIGHT"));
        return;
      }
      settings.LeftCamera = ids[0].trimmed().toStdString();
      settings.RightCamera = ids[1].trimmed().toStdString();
      break;
    }
    default:
      settings.SceneFile = d->ScenePathLineEdit->currentPath().toStdString();
      break;
  }
  settings.ReferenceTool = d->ReferenceLineEdit->text().trimmed().toStdString();
  settings.OpenIGTLinkPort = d->OpenIGTLinkCheckBox->isChecked() ? d->OpenIGTLinkPortSpinBox->value() : -1;
  settings.Refine = d->RefineComboBox->currentText().toStdString();

  std::string error;
  if (!logic->StartTracking(settings, error))
  {
    d->StatusLabel->setText(tr("Cannot start: %1").arg(QString::fromStdString(error)));
    return;
  }
  QStringList names;
  for (const std::string& name : logic->GetToolNames())
  {
    names << QString::fromStdString(name);
  }
  d->PivotCalibrationWidget->setToolNames(names);
  this->updateGUIFromLogic();
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModuleWidget::stopTracking()
{
  Q_D(qSlicerNIRTrackerModuleWidget);
  if (d->logic())
  {
    d->logic()->StopTracking();
  }
  this->updateGUIFromLogic();
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModuleWidget::onTipAccepted(const QString& tool, double x, double y, double z, double rmsMm)
{
  Q_D(qSlicerNIRTrackerModuleWidget);
  if (!d->logic())
  {
    return;
  }
  if (d->HasTipTransformSignal || d->logic()->SetToolTip(tool.toStdString(), x, y, z))
  {
    d->TipStatusLabel->setText(tr("%1TipTo%1 set (pivot RMS %2 mm)").arg(tool).arg(rmsMm, 0, 'f', 3));
  }
  else
  {
    d->TipStatusLabel->setText(tr("%1: the tip was not accepted").arg(tool));
  }
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModuleWidget::onTipTransformAccepted(const QString& tool, const QVector<double>& toolFromTipRowMajor)
{
  Q_D(qSlicerNIRTrackerModuleWidget);
  if (!d->logic())
  {
    return;
  }
  std::string error = "the result has " + std::to_string(toolFromTipRowMajor.size()) + " numbers, not 16";
  if (toolFromTipRowMajor.size() == 16)
  {
    std::array<double, 16> toolFromTip;
    std::copy(toolFromTipRowMajor.begin(), toolFromTipRowMajor.end(), toolFromTip.begin());
    if (d->logic()->SetToolTipTransform(tool.toStdString(), toolFromTip, &error))
    {
      d->TipStatusLabel->setText(tr("%1TipTo%1 set").arg(tool));
      return;
    }
  }
  d->TipStatusLabel->setText(tr("%1: the tip was not accepted: %2").arg(tool, QString::fromStdString(error)));
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModuleWidget::saveTipToToolFile()
{
  Q_D(qSlicerNIRTrackerModuleWidget);
  if (!d->logic())
  {
    return;
  }
  const QString tool = d->PivotCalibrationWidget->toolName();
  std::string error;
  if (d->logic()->SaveToolTipToFile(tool.toStdString(), error))
  {
    d->TipStatusLabel->setText(tr("%1's tip saved into its tool file").arg(tool));
  }
  else
  {
    d->TipStatusLabel->setText(tr("Not saved: %1").arg(QString::fromStdString(error)));
  }
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModuleWidget::acceptRig()
{
  Q_D(qSlicerNIRTrackerModuleWidget);
  std::string why;
  if (d->logic() && !d->logic()->AcceptRig(&why))
  {
    d->RigHealthLabel->setText(tr("Not accepted: %1").arg(QString::fromStdString(why)));
    return;
  }
  this->updateGUIFromLogic();
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModuleWidget::applyRigRefinement()
{
  Q_D(qSlicerNIRTrackerModuleWidget);
  std::string message;
  if (!d->logic())
  {
    return;
  }
  const bool applied = d->logic()->ApplyRigRefinement(&message);
  this->updateGUIFromLogic();
  if (!applied)
  {
    d->RigRefinementLabel->setText(tr("Not applied: %1").arg(QString::fromStdString(message)));
  }
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModuleWidget::startLearningTool()
{
  Q_D(qSlicerNIRTrackerModuleWidget);
  std::string error;
  if (d->logic() && !d->logic()->StartLearningTool(error))
  {
    d->NewToolStatusLabel->setText(tr("Cannot start: %1").arg(QString::fromStdString(error)));
    return;
  }
  d->NewToolStatusLabel->clear();
  this->updateNewToolStep();
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModuleWidget::cancelLearningTool()
{
  Q_D(qSlicerNIRTrackerModuleWidget);
  if (d->logic())
  {
    d->logic()->CancelLearningTool();
  }
  d->NewToolStatusLabel->setText(tr("Cancelled"));
  this->updateNewToolStep();
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModuleWidget::saveLearnedTool()
{
  Q_D(qSlicerNIRTrackerModuleWidget);
  const QString path = d->NewToolPathLineEdit->currentPath();
  if (!d->logic())
  {
    return;
  }
  if (path.isEmpty())
  {
    d->NewToolStatusLabel->setText(tr("Not saved: choose the new tool's file (NAME.json)"));
    return;
  }
  std::string message;
  const bool saved = d->logic()->SaveLearnedTool(path.toStdString(), message);
  d->NewToolStatusLabel->setText((saved ? tr("Saved: %1") : tr("Not saved: %1")).arg(QString::fromStdString(message)));
  this->updateNewToolStep();
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModuleWidget::updateNewToolStep()
{
  Q_D(qSlicerNIRTrackerModuleWidget);
  vtkSlicerNIRTrackerLogic* logic = d->logic();
  const bool tracking = logic && logic->IsTracking();
  const vtkSlicerNIRTrackerLogic::ToolLearningStatus status =
    logic ? logic->GetToolLearningStatus() : vtkSlicerNIRTrackerLogic::ToolLearningStatus();
  const bool learning = tracking && status.Active;
  d->LearnToolButton->setEnabled(tracking && !learning);
  d->CancelLearnToolButton->setEnabled(learning);
  d->SaveLearnedToolButton->setEnabled(learning && status.Views > 0);
  if (learning)
  {
    d->NewToolStatusLabel->setText(tr("%1 frames, %2 unexplained markers seen, %3 views of %4 markers, rotation %5 deg, "
                                      "uncertainty %6 mm%7")
                                     .arg(status.Frames)
                                     .arg(status.MarkersSeen)
                                     .arg(status.Views)
                                     .arg(status.MarkerCount)
                                     .arg(status.RotationDeg, 0, 'f', 1)
                                     .arg(status.UncertaintyMm, 0, 'f', 4)
                                     .arg(status.Done ? tr(": ready to save") : QString()));
  }
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModuleWidget::updateRate()
{
  Q_D(qSlicerNIRTrackerModuleWidget);
  vtkSlicerNIRTrackerLogic* logic = d->logic();
  if (!logic || !logic->IsTracking())
  {
    d->RateLabel->clear();
    return;
  }
  const vtkSlicerNIRTrackerLogic::RunStatus rate = logic->TakeRunStatus();
  d->RateLabel->setText(tr("%1 fps (%2 captured), latency p50 %3 ms, p99 %4 ms, %5 dropped")
                          .arg(rate.ProcessedFps, 0, 'f', 1)
                          .arg(rate.CaptureFps, 0, 'f', 1)
                          .arg(rate.LatencyP50Ms, 0, 'f', 2)
                          .arg(rate.LatencyP99Ms, 0, 'f', 2)
                          .arg(rate.FramesDropped));
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModuleWidget::updateGUIFromLogic()
{
  Q_D(qSlicerNIRTrackerModuleWidget);
  vtkSlicerNIRTrackerLogic* logic = d->logic();
  const bool tracking = logic && logic->IsTracking();
  d->StartButton->setEnabled(!tracking);
  d->StopButton->setEnabled(tracking);
  d->SourceCollapsibleButton->setEnabled(!tracking);
  if (!logic)
  {
    return;
  }
  const std::string error = logic->GetTrackingError();
  if (!error.empty())
  {
    d->StatusLabel->setText(tr("Tracking stopped: %1").arg(QString::fromStdString(error)));
  }
  else if (tracking)
  {
    const int port = logic->GetOpenIGTLinkPort();
    d->StatusLabel->setText(port >= 0 ? tr("Tracking; OpenIGTLinkIF server %1 on port %2")
                                          .arg(vtkSlicerNIRTrackerLogic::ServerConnectorName())
                                          .arg(port)
                                      : tr("Tracking"));
  }

  // The rig's health line (empty when not tracking); accepting is offered only while it holds every
  // tool back.
  d->RigHealthLabel->setText(QString::fromStdString(logic->GetRigHealth()));
  d->AcceptRigButton->setEnabled(tracking && logic->IsRigBumped());
  // A pending refinement says what it is expected to do; otherwise the refinement's latest news.
  const std::string proposal = tracking ? logic->GetRigRefinementProposal() : std::string();
  d->RigRefinementLabel->setText(proposal.empty() ? QString::fromStdString(logic->GetRigRefinementStatus())
                                                  : tr("Refinement proposed: %1").arg(QString::fromStdString(proposal)));
  d->ApplyRigRefinementButton->setEnabled(!proposal.empty());
  this->updateNewToolStep();

  const std::vector<vtkSlicerNIRTrackerLogic::ToolStatus> rows = logic->GetToolStatus();
  QTableWidget* table = d->ToolTableWidget;
  table->setRowCount(static_cast<int>(rows.size()));
  auto setCell = [table](int row, int column, const QString& text) {
    QTableWidgetItem* item = table->item(row, column);
    if (!item)
    {
      item = new QTableWidgetItem;
      table->setItem(row, column, item);
    }
    item->setText(text);
  };
  for (int i = 0; i < static_cast<int>(rows.size()); ++i)
  {
    const vtkSlicerNIRTrackerLogic::ToolStatus& row = rows[i];
    setCell(i, ColumnTool, QString::fromStdString(row.Name));
    setCell(i, ColumnVisible, row.Visible ? tr("yes") : QString::fromStdString(row.Status));
    setCell(i, ColumnFre, row.Visible ? QString::number(row.FreMm, 'f', 2) : QString());
    setCell(i, ColumnTipError, row.Visible && row.TipErrorMm > 0 ? QString::number(row.TipErrorMm, 'f', 2) : QString());
    setCell(i, ColumnMarkers, tr("%1/%2").arg(row.MarkersSeen).arg(row.MarkersTotal));
    setCell(i, ColumnReason, QString::fromStdString(row.Reason));
  }
}
