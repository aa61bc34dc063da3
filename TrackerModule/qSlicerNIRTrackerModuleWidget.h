/*==============================================================================

  NIRTracker: near-infrared stereo optical tracker, Slicer loadable module.

==============================================================================*/

#ifndef __qSlicerNIRTrackerModuleWidget_h
#define __qSlicerNIRTrackerModuleWidget_h

// Slicer includes
#include "qSlicerAbstractModuleWidget.h"

#include "qSlicerNIRTrackerModuleExport.h"

class qSlicerNIRTrackerModuleWidgetPrivate;
class vtkMRMLNode;

/// \ingroup Slicer_QtModules_NIRTracker
/// Start/stop tracking, tracker status (nir::TrackerStatusWidget) and pivot calibration
/// (nir::PivotCalibrationWidget, whose accepted tip becomes the <Tool>TipTo<Tool> transform).
class Q_SLICER_QTMODULES_NIRTRACKER_EXPORT qSlicerNIRTrackerModuleWidget : public qSlicerAbstractModuleWidget
{
  Q_OBJECT

public:
  typedef qSlicerAbstractModuleWidget Superclass;
  qSlicerNIRTrackerModuleWidget(QWidget* parent = nullptr);
  ~qSlicerNIRTrackerModuleWidget() override;

public slots:
  void startTracking();
  void stopTracking();
  void onTipAccepted(const QString& tool, double x, double y, double z, double rmsMm);

protected slots:
  void updateGUIFromLogic();

protected:
  QScopedPointer<qSlicerNIRTrackerModuleWidgetPrivate> d_ptr;

  void setup() override;

private:
  Q_DECLARE_PRIVATE(qSlicerNIRTrackerModuleWidget);
  Q_DISABLE_COPY(qSlicerNIRTrackerModuleWidget);
};

#endif
