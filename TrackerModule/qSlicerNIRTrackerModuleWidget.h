/*==============================================================================

  NIRTracker: near-infrared stereo optical tracker, Slicer loadable module.

==============================================================================*/

#ifndef __qSlicerNIRTrackerModuleWidget_h
#define __qSlicerNIRTrackerModuleWidget_h

// Slicer includes
#include "qSlicerAbstractModuleWidget.h"

#include "qSlicerNIRTrackerModuleExport.h"

// Qt includes
#include <QVector>

class qSlicerNIRTrackerModuleWidgetPrivate;
class vtkMRMLNode;

/// \ingroup Slicer_QtModules_NIRTracker
/// Source (simulator, sequence, cameras), rig and tool files, start/stop; a live tool table
/// (visible, FRE, predicted tip error, markers seen, why not visible), frame rate and latency;
/// pivot calibration (nir::PivotCalibrationWidget), whose accepted tip becomes <Tool>TipTo<Tool>
/// and can be saved into the tool file. Settings are kept in QSettings ("NIRTracker/...") from one
/// Slicer start to the next. The run itself is set up by the logic (nir::OpenRun, as `nirtrack`).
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
  /// nir::PivotCalibrationWidget::tipAccepted: tip_in_tool (mm).
  void onTipAccepted(const QString& tool, double x, double y, double z, double rmsMm);
  /// nir::PivotCalibrationWidget::tipTransformAccepted (when the widget has it): a full
  /// tool_from_tip, 16 numbers row-major.
  void onTipTransformAccepted(const QString& tool, const QVector<double>& toolFromTipRowMajor);
  void saveTipToToolFile();
  /// The rig found BUMPED is used as it is (vtkSlicerNIRTrackerLogic::AcceptRig).
  void acceptRig();
  /// The proposed refinement of a bumped rig is applied (vtkSlicerNIRTrackerLogic::ApplyRigRefinement).
  void applyRigRefinement();
  /// "New tool": start collecting, cancel, learn and save (vtkSlicerNIRTrackerLogic::SaveLearnedTool).
  void startLearningTool();
  void cancelLearningTool();
  void saveLearnedTool();

protected slots:
  void updateGUIFromLogic();
  void updateRate();
  void updateSourceRows();
  void updateNewToolStep();

protected:
  QScopedPointer<qSlicerNIRTrackerModuleWidgetPrivate> d_ptr;

  void setup() override;

private:
  Q_DECLARE_PRIVATE(qSlicerNIRTrackerModuleWidget);
  Q_DISABLE_COPY(qSlicerNIRTrackerModuleWidget);
};

#endif
