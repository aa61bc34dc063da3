/*==============================================================================

  NIRTracker: near-infrared stereo optical tracker, Slicer loadable module.

==============================================================================*/

// Qt includes
#include <QDebug>
#include <QTimer>

// Slicer includes
#include "qSlicerNIRTrackerModuleWidget.h"
#include "ui_qSlicerNIRTrackerModuleWidget.h"

// NIRTracker Logic includes
#include "vtkSlicerNIRTrackerLogic.h"

// NIRTracker widgets (Widgets/, tested without Slicer)
#include "pivot_calibration_widget.h"
#include "tracker_status_widget.h"

//-----------------------------------------------------------------------------
class qSlicerNIRTrackerModuleWidgetPrivate : public Ui_qSlicerNIRTrackerModuleWidget
{
public:
  qSlicerNIRTrackerModuleWidgetPrivate();

  vtkSlicerNIRTrackerLogic* logic() const;

  qSlicerNIRTrackerModuleWidget* q_ptr = nullptr;
  QTimer StateTimer;
};

//-----------------------------------------------------------------------------
// qSlicerNIRTrackerModuleWidgetPrivate methods

//-----------------------------------------------------------------------------
qSlicerNIRTrackerModuleWidgetPrivate::qSlicerNIRTrackerModuleWidgetPrivate()
{
}

//-----------------------------------------------------------------------------
vtkSlicerNIRTrackerLogic* qSlicerNIRTrackerModuleWidgetPrivate::logic() const
{
  return vtkSlicerNIRTrackerLogic::SafeDownCast(this->q_ptr->logic());
}

//-----------------------------------------------------------------------------
// qSlicerNIRTrackerModuleWidget methods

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

  connect(d->StartButton, SIGNAL(clicked()), this, SLOT(startTracking()));
  connect(d->StopButton, SIGNAL(clicked()), this, SLOT(stopTracking()));
  connect(d->PivotCalibrationWidget, SIGNAL(tipAccepted(QString, double, double, double, double)),
          this, SLOT(onTipAccepted(QString, double, double, double, double)));

  vtkSlicerNIRTrackerLogic* logic = d->logic();
  if (logic)
  {
    // Both widgets read the logic's buffer on the main thread; the buffer lives as long as the logic.
    d->TrackerStatusWidget->setPoseBuffer(logic->GetPoseBuffer(), 100);
    d->PivotCalibrationWidget->setPoseBuffer(logic->GetPoseBuffer());
  }
  d->StateTimer.setInterval(250);
  connect(&d->StateTimer, SIGNAL(timeout()), this, SLOT(updateGUIFromLogic()));
  d->StateTimer.start();
  this->updateGUIFromLogic();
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
  vtkSlicerNIRTrackerLogic::TrackerSettings settings;
  settings.RigFile = d->RigPathLineEdit->currentPath().toStdString();
  const QString tools = d->ToolsPathLineEdit->currentPath();
  if (!tools.isEmpty())
  {
    settings.ToolFiles.push_back(tools.toStdString());
  }
  if (d->SourceComboBox->currentIndex() == 0)
  {
    settings.InputSequence = d->SequencePathLineEdit->currentPath().toStdString();
  }
  else
  {
    const QStringList ids = d->CamerasLineEdit->text().split(',', QString::SkipEmptyParts);
    if (ids.size() == 2)
    {
      settings.LeftCamera = ids[0].trimmed().toStdString();
      settings.RightCamera = ids[1].trimmed().toStdString();
    }
  }
  settings.ReferenceTool = d->ReferenceLineEdit->text().trimmed().toStdString();
  settings.OpenIGTLinkPort = d->OpenIGTLinkCheckBox->isChecked() ? d->OpenIGTLinkPortSpinBox->value() : -1;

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
  if (d->logic()->SetToolTip(tool.toStdString(), x, y, z))
  {
    d->TipStatusLabel->setText(tr("%1TipTo%1 set (pivot RMS %2 mm)").arg(tool).arg(rmsMm, 0, 'f', 3));
  }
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
    d->StatusLabel->setText(port >= 0 ? tr("Tracking; OpenIGTLink on port %1").arg(port) : tr("Tracking"));
  }
}
