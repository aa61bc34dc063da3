set(KIT qSlicer${MODULE_NAME}Module)

#-----------------------------------------------------------------------------
# Each test runs the module logic on a real vtkMRMLScene (Slicer's MRML libraries).
set(KIT_TEST_SRCS
  vtkSlicer${MODULE_NAME}LogicTest1.cxx
  vtkSlicer${MODULE_NAME}SlicerIGTReadTest.cxx
  vtkSlicer${MODULE_NAME}TipTest.cxx
  vtkSlicer${MODULE_NAME}SceneSaveTest.cxx
  )

#-----------------------------------------------------------------------------
slicerMacroConfigureModuleCxxTestDriver(
  NAME ${KIT}
  SOURCES ${KIT_TEST_SRCS}
  TARGET_LIBRARIES vtkSlicer${MODULE_NAME}ModuleLogic
  WITH_VTK_DEBUG_LEAKS_CHECK
  WITH_VTK_ERROR_OUTPUT_CHECK
  )

#-----------------------------------------------------------------------------
simple_test(vtkSlicer${MODULE_NAME}LogicTest1)
simple_test(vtkSlicer${MODULE_NAME}SlicerIGTReadTest)
simple_test(vtkSlicer${MODULE_NAME}TipTest)
simple_test(vtkSlicer${MODULE_NAME}SceneSaveTest)
