/*==============================================================================

  NIRTracker: the application test (see the header). Each line it prints starts with
  "nir-app-test:"; the last is "nir-app-test: PASSED" or "nir-app-test: FAILED: <why>".
  Environment:
    NIRTRACKER_APP_TEST=track          run the steps below (without it the module does nothing)
    NIRTRACKER_APP_TEST_SCREENSHOT=F   also save the main window (or the module panel) as PNG F
                                       while the simulated tools are tracked

  Steps, each through what a person uses (the module selector or the module's widget, its
  buttons, the application's scene):
    1. the NIRTracker module is loaded, with its logic;
    2. it is selected, so that its widget is created and entered;
    3. the simulator is chosen as source and Start is clicked;
    4. ToolAToTracker updates in the application's scene with OpenIGTLinkIF's attributes
       (OpenIGTLink.TransformValid 1, TransformStatus OK), and ToolATipToToolA sits under it;
    5. Stop is clicked and the pipeline stops;
    6. the application is asked to exit with the result.

==============================================================================*/

#include "qSlicerNIRTrackerAppTestModule.h"

// Slicer includes
#include <qSlicerAbstractModuleWidget.h>
#include <qSlicerApplication.h>
#include <qSlicerModuleManager.h>
#include <qSlicerModuleSelectorToolBar.h>

// NIRTracker includes
#include <vtkSlicerNIRTrackerLogic.h>

// MRML includes
#include <vtkMRMLLinearTransformNode.h>
#include <vtkMRMLScene.h>

// VTK includes
#include <vtkMatrix4x4.h>
#include <vtkNew.h>

// Qt includes
#include <QComboBox>
#include <QElapsedTimer>
#include <QLabel>
#include <QMainWindow>
#include <QPixmap>
#include <QPushButton>
#include <QTableWidget>
#include <QTimer>

// STD includes
#include <cstdlib>
#include <iostream>
#include <string>

namespace
{
// Long enough on a loaded 2-core machine for the simulator's first frames and the rig check that
// comes before any valid pose (14 s seen beside a compile).
const int kTrackingDeadlineMs = 60000;
// Transform updates that must reach the scene before the tool counts as tracked.
const int kUpdatesWanted = 10;

void Say(const std::string& line)
{
  std::cout << "nir-app-test: " << line << std::endl;
}

std::string Attribute(vtkMRMLNode* node, const char* name)
{
  const char* value = node ? node->GetAttribute(name) : nullptr;
  return value ? value : "";
}
} // namespace

//-----------------------------------------------------------------------------
class qSlicerNIRTrackerAppTestModulePrivate
{
public:
  enum Step
  {
    FindModule,
    SelectModule,
    StartSimulator,
    WaitForTool,
    Stop,
    WaitForStop,
    Done
  };

  bool fail(const std::string& why);
  bool findModule();
  bool selectModule();
  bool startSimulator();
  /// False while waiting; true when the tool was tracked (or the test failed).
  bool waitForTool();
  bool stop();
  bool waitForStop();

  QTimer StepTimer;
  QElapsedTimer StepClock;
  Step Current = FindModule;
  bool Failed = false;
  QString Screenshot;
  qSlicerAbstractCoreModule* Module = nullptr;
  vtkSlicerNIRTrackerLogic* Logic = nullptr;
  qSlicerAbstractModuleWidget* Widget = nullptr;
  int Updates = 0;
  vtkNew<vtkMatrix4x4> LastMatrix;
};

//-----------------------------------------------------------------------------
bool qSlicerNIRTrackerAppTestModulePrivate::fail(const std::string& why)
{
  Say("FAILED: " + why);
  this->Failed = true;
  this->Current = Done;
  return true;
}

//-----------------------------------------------------------------------------
bool qSlicerNIRTrackerAppTestModulePrivate::findModule()
{
  qSlicerApplication* app = qSlicerApplication::application();
  this->Module = app->moduleManager()->module("NIRTracker");
  if (!this->Module)
  {
    return this->fail("the application has no module NIRTracker");
  }
  this->Logic = vtkSlicerNIRTrackerLogic::SafeDownCast(this->Module->logic());
  if (!this->Logic || this->Logic->GetMRMLScene() != app->mrmlScene())
  {
    return this->fail("NIRTracker has no logic on the application's scene");
  }
  Say("module NIRTracker loaded, title \"" + this->Module->title().toStdString() + "\", logic " +
      this->Logic->GetClassName());
  return true;
}

//-----------------------------------------------------------------------------
bool qSlicerNIRTrackerAppTestModulePrivate::selectModule()
{
  qSlicerApplication* app = qSlicerApplication::application();
  QMainWindow* window = app->mainWindow();
  qSlicerModuleSelectorToolBar* selector =
    window ? window->findChild<qSlicerModuleSelectorToolBar*>() : nullptr;
  if (selector)
  {
    // What a click in the module selector does: the module panel creates and enters the widget.
    selector->selectModule("NIRTracker");
    Say("selected NIRTracker in the main window's module selector");
  }
  else
  {
    // Without a main window (--no-main-window) there is no panel: create and enter the widget as
    // the panel would.
    qSlicerAbstractModuleWidget* widget =
      dynamic_cast<qSlicerAbstractModuleWidget*>(this->Module->widgetRepresentation());
    if (widget)
    {
      widget->enter();
    }
    Say("created and entered the NIRTracker widget (no main window)");
  }
  this->Widget = dynamic_cast<qSlicerAbstractModuleWidget*>(this->Module->widgetRepresentation());
  if (!this->Widget || !this->Widget->isEntered())
  {
    return this->fail("the NIRTracker widget was not created and entered");
  }
  return true;
}

//-----------------------------------------------------------------------------
bool qSlicerNIRTrackerAppTestModulePrivate::startSimulator()
{
  QComboBox* source = this->Widget->findChild<QComboBox*>("SourceComboBox");
  QPushButton* start = this->Widget->findChild<QPushButton*>("StartButton");
  if (!source || !start)
  {
    return this->fail("the widget has no SourceComboBox or StartButton");
  }
  const int simulator = source->findText("Simulator", Qt::MatchStartsWith);
  if (simulator < 0)
  {
    return this->fail("the source list has no simulator");
  }
  source->setCurrentIndex(simulator);
  // The refinement of a bumped rig, as `nirtrack serve --refine`: ask (the default), auto, off.
  QComboBox* refine = this->Widget->findChild<QComboBox*>("RefineComboBox");
  if (!refine || refine->findText("ask") < 0 || refine->findText("auto") < 0 || refine->findText("off") < 0)
  {
    return this->fail("the widget has no RefineComboBox with ask, auto and off");
  }
  refine->setCurrentIndex(refine->findText("ask"));
  start->click();
  if (!this->Logic->IsTracking())
  {
    return this->fail("Start did not start tracking: " + this->Logic->GetTrackingError());
  }
  Say("source \"" + source->currentText().toStdString() + "\", Start clicked, tracking");
  return true;
}

//-----------------------------------------------------------------------------
bool qSlicerNIRTrackerAppTestModulePrivate::waitForTool()
{
  vtkMRMLScene* scene = qSlicerApplication::application()->mrmlScene();
  vtkMRMLLinearTransformNode* tool =
    vtkMRMLLinearTransformNode::SafeDownCast(scene->GetFirstNodeByName("ToolAToTracker"));
  if (tool && Attribute(tool, "OpenIGTLink.TransformValid") == "1")
  {
    vtkNew<vtkMatrix4x4> matrix;
    tool->GetMatrixTransformToParent(matrix);
    bool changed = false;
    for (int i = 0; i < 16; ++i)
    {
      changed = changed || matrix->GetElement(i / 4, i % 4) != this->LastMatrix->GetElement(i / 4, i % 4);
    }
    if (changed)
    {
      ++this->Updates;
      this->LastMatrix->DeepCopy(matrix);
    }
  }
  // A screenshot waits until the panel's rate line has been refreshed (every second).
  const int shownForMs = this->Screenshot.isEmpty() ? 0 : 2500;
  if (this->Updates < kUpdatesWanted || this->StepClock.elapsed() < shownForMs)
  {
    if (this->StepClock.elapsed() > kTrackingDeadlineMs)
    {
      return this->fail("ToolAToTracker was updated " + std::to_string(this->Updates) + " times in " +
                        std::to_string(kTrackingDeadlineMs / 1000) + " s (tracking error: '" +
                        this->Logic->GetTrackingError() + "')");
    }
    return false;
  }
  if (Attribute(tool, "OpenIGTLink.TransformStatus") != "OK" || Attribute(tool, "TransformStatus") != "OK")
  {
    return this->fail("ToolAToTracker is valid but its TransformStatus is '" + Attribute(tool, "TransformStatus") + "'");
  }
  vtkMRMLNode* tip = scene->GetFirstNodeByName("ToolATipToToolA");
  vtkMRMLTransformNode* tipNode = vtkMRMLTransformNode::SafeDownCast(tip);
  if (!tipNode || tipNode->GetParentTransformNode() != tool)
  {
    return this->fail("no ToolATipToToolA under ToolAToTracker");
  }
  QTableWidget* table = this->Widget->findChild<QTableWidget*>("ToolTableWidget");
  if (!table || table->rowCount() < 1)
  {
    return this->fail("the widget's tool table is empty");
  }
  // The panel's rig line (refreshed every 250 ms) follows the check that let the tool be valid; the
  // Accept button is offered only for a BUMPED rig.
  QLabel* rigHealth = this->Widget->findChild<QLabel*>("RigHealthLabel");
  QPushButton* acceptRig = this->Widget->findChild<QPushButton*>("AcceptRigButton");
  if (!rigHealth || !acceptRig)
  {
    return this->fail("the widget has no RigHealthLabel or AcceptRigButton");
  }
  const QString rigLine = rigHealth->text();
  if (!rigLine.startsWith("rig OK") && !rigLine.startsWith("rig DEGRADED"))
  {
    if (this->StepClock.elapsed() > kTrackingDeadlineMs)
    {
      return this->fail("the tool is valid but the panel's rig line reads '" + rigLine.toStdString() + "'");
    }
    return false;
  }
  if (acceptRig->isEnabled())
  {
    return this->fail("Accept rig is offered for a rig that is not BUMPED: '" + rigLine.toStdString() + "'");
  }
  // Nothing to refine in a rig checked OK: no proposal, nothing to apply (the refinement itself is
  // vtkSlicerNIRTrackerRigRefinementTest's).
  QLabel* refinement = this->Widget->findChild<QLabel*>("RigRefinementLabel");
  QPushButton* applyRefinement = this->Widget->findChild<QPushButton*>("ApplyRigRefinementButton");
  if (!refinement || !applyRefinement)
  {
    return this->fail("the widget has no RigRefinementLabel or ApplyRigRefinementButton");
  }
  if (applyRefinement->isEnabled() || !this->Logic->GetRigRefinementProposal().empty())
  {
    return this->fail("Apply refined rig is offered for a rig that is not BUMPED: '" + refinement->text().toStdString() + "'");
  }
  const double t[3] = { this->LastMatrix->GetElement(0, 3), this->LastMatrix->GetElement(1, 3),
                        this->LastMatrix->GetElement(2, 3) };
  Say("ToolAToTracker updated " + std::to_string(this->Updates) + " times in " +
      std::to_string(this->StepClock.elapsed()) + " ms, valid, TransformStatus OK, at (" +
      std::to_string(t[0]) + ", " + std::to_string(t[1]) + ", " + std::to_string(t[2]) +
      ") mm; ToolATipToToolA under it; tool table " + std::to_string(table->rowCount()) + " rows; panel: " +
      rigLine.left(rigLine.indexOf(':')).toStdString());
  if (!this->Screenshot.isEmpty())
  {
    QMainWindow* window = qSlicerApplication::application()->mainWindow();
    QWidget* shown = window ? static_cast<QWidget*>(window) : static_cast<QWidget*>(this->Widget);
    if (!shown->grab().save(this->Screenshot))
    {
      return this->fail("could not save the screenshot " + this->Screenshot.toStdString());
    }
    Say("screenshot " + this->Screenshot.toStdString());
  }
  return true;
}

//-----------------------------------------------------------------------------
bool qSlicerNIRTrackerAppTestModulePrivate::stop()
{
  // The New tool step's buttons reach the logic (what it learns is vtkSlicerNIRTrackerLearnToolTest's).
  QPushButton* learn = this->Widget->findChild<QPushButton*>("LearnToolButton");
  QPushButton* cancel = this->Widget->findChild<QPushButton*>("CancelLearnToolButton");
  if (!learn || !cancel || !learn->isEnabled() || cancel->isEnabled())
  {
    return this->fail("the New tool step does not offer Show tool (and only it) while tracking");
  }
  learn->click();
  if (!this->Logic->GetToolLearningStatus().Active || !cancel->isEnabled())
  {
    return this->fail("Show tool did not start collecting");
  }
  cancel->click();
  if (this->Logic->GetToolLearningStatus().Active || !learn->isEnabled())
  {
    return this->fail("Cancel did not stop collecting");
  }
  Say("New tool: Show tool started collecting, Cancel stopped it");
  QPushButton* stop = this->Widget->findChild<QPushButton*>("StopButton");
  if (!stop)
  {
    return this->fail("the widget has no StopButton");
  }
  stop->click();
  Say("Stop clicked");
  return true;
}

//-----------------------------------------------------------------------------
bool qSlicerNIRTrackerAppTestModulePrivate::waitForStop()
{
  if (this->Logic->IsTracking())
  {
    if (this->StepClock.elapsed() > 5000)
    {
      return this->fail("still tracking 5 s after Stop");
    }
    return false;
  }
  Say("tracking stopped");
  return true;
}

//-----------------------------------------------------------------------------
qSlicerNIRTrackerAppTestModule::qSlicerNIRTrackerAppTestModule(QObject* _parent)
  : Superclass(_parent)
  , d_ptr(new qSlicerNIRTrackerAppTestModulePrivate)
{
  Q_D(qSlicerNIRTrackerAppTestModule);
  d->StepTimer.setInterval(20);
  connect(&d->StepTimer, SIGNAL(timeout()), this, SLOT(step()));
}

//-----------------------------------------------------------------------------
qSlicerNIRTrackerAppTestModule::~qSlicerNIRTrackerAppTestModule() = default;

//-----------------------------------------------------------------------------
QString qSlicerNIRTrackerAppTestModule::helpText() const
{
  return "Drives the NIRTracker module inside the application for its tests (NIRTRACKER_APP_TEST).";
}

QString qSlicerNIRTrackerAppTestModule::acknowledgementText() const
{
  return QString();
}

QStringList qSlicerNIRTrackerAppTestModule::contributors() const
{
  return QStringList() << "NIRTracker developers";
}

QStringList qSlicerNIRTrackerAppTestModule::categories() const
{
  return QStringList() << "Testing";
}

QStringList qSlicerNIRTrackerAppTestModule::dependencies() const
{
  // Loaded after NIRTracker, whose module and logic it drives.
  return QStringList() << "NIRTracker";
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerAppTestModule::setup()
{
  this->Superclass::setup();
  Q_D(qSlicerNIRTrackerAppTestModule);
  if (qgetenv("NIRTRACKER_APP_TEST") != "track")
  {
    return;
  }
  d->Screenshot = QString::fromLocal8Bit(qgetenv("NIRTRACKER_APP_TEST_SCREENSHOT"));
  connect(qSlicerApplication::application(), SIGNAL(startupCompleted()), this, SLOT(start()));
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerAppTestModule::start()
{
  Q_D(qSlicerNIRTrackerAppTestModule);
  Say("application started");
  QMainWindow* window = qSlicerApplication::application()->mainWindow();
  if (window && !d->Screenshot.isEmpty())
  {
    window->resize(1500, 950);  // room for the module panel's table
  }
  d->StepClock.start();
  d->StepTimer.start();
}

//-----------------------------------------------------------------------------
void qSlicerNIRTrackerAppTestModule::step()
{
  Q_D(qSlicerNIRTrackerAppTestModule);
  bool advance = true;
  switch (d->Current)
  {
    case qSlicerNIRTrackerAppTestModulePrivate::FindModule: advance = d->findModule(); break;
    case qSlicerNIRTrackerAppTestModulePrivate::SelectModule: advance = d->selectModule(); break;
    case qSlicerNIRTrackerAppTestModulePrivate::StartSimulator: advance = d->startSimulator(); break;
    case qSlicerNIRTrackerAppTestModulePrivate::WaitForTool: advance = d->waitForTool(); break;
    case qSlicerNIRTrackerAppTestModulePrivate::Stop: advance = d->stop(); break;
    case qSlicerNIRTrackerAppTestModulePrivate::WaitForStop: advance = d->waitForStop(); break;
    case qSlicerNIRTrackerAppTestModulePrivate::Done: break;
  }
  if (d->Current != qSlicerNIRTrackerAppTestModulePrivate::Done && advance)
  {
    d->Current = static_cast<qSlicerNIRTrackerAppTestModulePrivate::Step>(d->Current + 1);
    d->StepClock.restart();
  }
  if (d->Current == qSlicerNIRTrackerAppTestModulePrivate::Done)
  {
    d->StepTimer.stop();
    Say(d->Failed ? "exiting with 1" : "PASSED");
    // Slicer's exec() returns the code given to QCoreApplication::exit.
    qSlicerApplication::exit(d->Failed ? EXIT_FAILURE : EXIT_SUCCESS);
  }
}

//-----------------------------------------------------------------------------
qSlicerAbstractModuleRepresentation* qSlicerNIRTrackerAppTestModule::createWidgetRepresentation()
{
  return nullptr;
}

//-----------------------------------------------------------------------------
vtkMRMLAbstractLogic* qSlicerNIRTrackerAppTestModule::createLogic()
{
  return nullptr;
}
