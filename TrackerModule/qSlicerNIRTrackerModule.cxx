/*==============================================================================

  NIRTracker: near-infrared stereo optical tracker, Slicer loadable module.

==============================================================================*/

// Qt includes
#include <QTimer>

// NIRTracker Logic includes
#include <vtkSlicerNIRTrackerLogic.h>

// NIRTracker includes
#include "qSlicerNIRTrackerModule.h"
#include "qSlicerNIRTrackerModuleWidget.h"

//-----------------------------------------------------------------------------
class qSlicerNIRTrackerModulePrivate
{
public:
  qSlicerNIRTrackerModulePrivate();

  QTimer UpdateTimer;
};

//-----------------------------------------------------------------------------
// qSlicerNIRTrackerModulePrivate methods

//-----------------------------------------------------------------------------
qSlicerNIRTrackerModulePrivate::qSlicerNIRTrackerModulePrivate()
{
  this->UpdateTimer.setInterval(10);
}

//-----------------------------------------------------------------------------
// qSlicerNIRTrackerModule methods

//-----------------------------------------------------------------------------
qSlicerNIRTrackerModule::qSlicerNIRTrackerModule(QObject* _parent)
  : Superclass(_parent)
  , d_ptr(new qSlicerNIRTrackerModulePrivate)
{
  Q_D(qSlicerNIRTrackerModule);
  connect(&d->UpdateTimer, SIGNAL(timeout()), this, SLOT(updateTransforms()));
}

//-----------------------------------------------------------------------------
qSlicerNIRTrackerModule::~qSlicerNIRTrackerModule()
{
  Q_D(qSlicerNIRTrackerModule);
  d->UpdateTimer.stop();
}

//-----------------------------------------------------------------------------
QString qSlicerNIRTrackerModule::helpText() const
{
  return "Tracks passive-marker tools with a near-infrared stereo camera pair (NIRTracker) and "
         "publishes each tool's pose as a linear transform node named &lt;Tool&gt;ToTracker with "
         "the attributes OpenIGTLinkIF gives a PlusServer connection's nodes (OpenIGTLink.TransformValid, "
         "TransformStatus), so SlicerIGT's modules use it as they would a PlusServer. Tool tips are "
         "&lt;Tool&gt;TipTo&lt;Tool&gt; under the tool's node, from the tool files or from pivot "
         "calibration. Other programs can receive the transforms through an OpenIGTLinkIF server "
         "connector. See docs/slicer.md.";
}

//-----------------------------------------------------------------------------
QString qSlicerNIRTrackerModule::acknowledgementText() const
{
  return "Implements Wang, Zhong, Zhu, \"A near-infrared binocular system for optical instrument "
         "tracking\", Infrared and Laser Engineering (2022).";
}

//-----------------------------------------------------------------------------
QStringList qSlicerNIRTrackerModule::contributors() const
{
  QStringList moduleContributors;
  moduleContributors << QString("NIRTracker developers");
  return moduleContributors;
}

//-----------------------------------------------------------------------------
QIcon qSlicerNIRTrackerModule::icon() const
{
  return QIcon(":/Icons/NIRTracker.png");
}

//-----------------------------------------------------------------------------
QStringList qSlicerNIRTrackerModule::categories() const
{
  return QStringList() << "IGT";
}

//-----------------------------------------------------------------------------
QStringList qSlicerNIRTrackerModule::dependencies() const
{
  // OpenIGTLinkIF is optional: only serving OpenIGTLink needs it (its connector node, by class name).
  return QStringList();
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModule::setUpdateIntervalMs(int interval)
{
  Q_D(qSlicerNIRTrackerModule);
  d->UpdateTimer.setInterval(interval);
}

//-----------------------------------------------------------------------------
int qSlicerNIRTrackerModule::updateIntervalMs() const
{
  Q_D(const qSlicerNIRTrackerModule);
  return d->UpdateTimer.interval();
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModule::setup()
{
  this->Superclass::setup();
  Q_D(qSlicerNIRTrackerModule);
  // The module (not its widget) owns the timer: transforms keep updating with the module hidden.
  d->UpdateTimer.start();
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerModule::updateTransforms()
{
  vtkSlicerNIRTrackerLogic* logic = vtkSlicerNIRTrackerLogic::SafeDownCast(this->logic());
  if (logic)
  {
    logic->UpdateTransformNodes();
  }
}

//-----------------------------------------------------------------------------
qSlicerAbstractModuleRepresentation* qSlicerNIRTrackerModule::createWidgetRepresentation()
{
  return new qSlicerNIRTrackerModuleWidget;
}

//-----------------------------------------------------------------------------
vtkMRMLAbstractLogic* qSlicerNIRTrackerModule::createLogic()
{
  return vtkSlicerNIRTrackerLogic::New();
}
