/*==============================================================================

  NIRTracker: near-infrared stereo optical tracker, Slicer loadable module.

==============================================================================*/

#ifndef __qSlicerNIRTrackerModule_h
#define __qSlicerNIRTrackerModule_h

// Slicer includes
#include "qSlicerLoadableModule.h"

#include "qSlicerNIRTrackerModuleExport.h"

class qSlicerNIRTrackerModulePrivate;

/// \ingroup Slicer_QtModules_NIRTracker
/// Owns the module-level timer that moves poses from the logic's latest-pose buffer (filled by the
/// tracking thread) into MRML transform nodes, on the main thread, whether or not the module's
/// widget is shown (as SlicerOpenIGTLink's module does for its connectors).
class Q_SLICER_QTMODULES_NIRTRACKER_EXPORT qSlicerNIRTrackerModule : public qSlicerLoadableModule
{
  Q_OBJECT
  Q_PLUGIN_METADATA(IID "org.slicer.modules.loadable.qSlicerLoadableModule/1.0");
  Q_INTERFACES(qSlicerLoadableModule);

public:
  typedef qSlicerLoadableModule Superclass;
  explicit qSlicerNIRTrackerModule(QObject* parent = nullptr);
  ~qSlicerNIRTrackerModule() override;

  qSlicerGetTitleMacro(QTMODULE_TITLE);

  QString helpText() const override;
  QString acknowledgementText() const override;
  QStringList contributors() const override;

  QIcon icon() const override;

  QStringList categories() const override;
  QStringList dependencies() const override;

  /// Interval of the transform update timer (ms); default 10 (100 Hz, above the cameras' rate).
  void setUpdateIntervalMs(int interval);
  int updateIntervalMs() const;

protected:
  /// Initialize the module: starts the update timer.
  void setup() override;

  /// Create and return the widget representation associated to this module
  qSlicerAbstractModuleRepresentation* createWidgetRepresentation() override;

  /// Create and return the logic associated to this module
  vtkMRMLAbstractLogic* createLogic() override;

protected slots:
  /// Main thread: copies the newest poses into the transform nodes.
  void updateTransforms();

protected:
  QScopedPointer<qSlicerNIRTrackerModulePrivate> d_ptr;

private:
  Q_DECLARE_PRIVATE(qSlicerNIRTrackerModule);
  Q_DISABLE_COPY(qSlicerNIRTrackerModule);
};

#endif
