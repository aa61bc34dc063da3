/*==============================================================================

  NIRTracker: a hidden module that drives the NIRTracker module inside a running Slicer
  application, as a person would through its panel, and exits with the result (0 passed, 1 failed).
  Built only for the tests (never installed or packaged) into a folder of its own, so that the
  application loads it only when that folder is given as an additional module path
  (Testing/App/run_app_test.py). Without Python, this is the application's test driver.

==============================================================================*/

#ifndef __qSlicerNIRTrackerAppTestModule_h
#define __qSlicerNIRTrackerAppTestModule_h

#include "qSlicerLoadableModule.h"

#include "qSlicerNIRTrackerAppTestModuleExport.h"

class qSlicerNIRTrackerAppTestModulePrivate;

class Q_SLICER_QTMODULES_NIRTRACKERAPPTEST_EXPORT qSlicerNIRTrackerAppTestModule : public qSlicerLoadableModule
{
  Q_OBJECT
  Q_PLUGIN_METADATA(IID "org.slicer.modules.loadable.qSlicerLoadableModule/1.0");
  Q_INTERFACES(qSlicerLoadableModule);

public:
  typedef qSlicerLoadableModule Superclass;
  explicit qSlicerNIRTrackerAppTestModule(QObject* parent = nullptr);
  ~qSlicerNIRTrackerAppTestModule() override;

  qSlicerGetTitleMacro("NIRTracker application test");

  QString helpText() const override;
  QString acknowledgementText() const override;
  QStringList contributors() const override;
  QStringList categories() const override;
  QStringList dependencies() const override;
  bool isHidden() const override { return true; }

protected slots:
  /// qSlicerApplication::startupCompleted: every module is loaded and set up.
  void start();
  /// One step of the test each time it is called (a QTimer), so that Qt's event loop and the
  /// NIRTracker module's timer keep running in between, as in a person's session.
  void step();

protected:
  void setup() override;
  qSlicerAbstractModuleRepresentation* createWidgetRepresentation() override;
  vtkMRMLAbstractLogic* createLogic() override;

  QScopedPointer<qSlicerNIRTrackerAppTestModulePrivate> d_ptr;

private:
  Q_DECLARE_PRIVATE(qSlicerNIRTrackerAppTestModule);
  Q_DISABLE_COPY(qSlicerNIRTrackerAppTestModule);
};

#endif
