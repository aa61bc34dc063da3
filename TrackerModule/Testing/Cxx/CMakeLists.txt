set(KIT qSlicer${MODULE_NAME}Module)

#-----------------------------------------------------------------------------
# Each test runs the module logic on a real vtkMRMLScene (Slicer's MRML libraries).
set(KIT_TEST_SRCS
  vtkSlicer${MODULE_NAME}LogicTest1.cxx
  vtkSlicer${MODULE_NAME}NodeEventsTest.cxx
  vtkSlicer${MODULE_NAME}TipTest.cxx
  vtkSlicer${MODULE_NAME}SceneSaveTest.cxx
  vtkSlicer${MODULE_NAME}LearnToolTest.cxx
  vtkSlicer${MODULE_NAME}RigRefinementTest.cxx
  )
set(KIT_TEST_LIBRARIES vtkSlicer${MODULE_NAME}ModuleLogic)

# With SlicerOpenIGTLink's and SlicerIGT's real logic (-DSlicerIGT_DIR=<slicer-sdk igt/build-igt.sh's
# folder>): the module's nodes under OpenIGTLinkIF's server connector, SlicerIGT's Pivot Calibration
# and Watchdog. Found here, not at top level: ../SlicerIGT2024 finds a second build of it.
if(SlicerIGT_DIR)
  # The project's OpenIGTLink (Debian's 1.11, for `nirtrack serve`) is not SlicerOpenIGTLink's 3.1:
  # forgotten in this folder, so that OpenIGTLinkIO's package finds its own.
  unset(OpenIGTLink_FOUND)
  find_package(SlicerIGT REQUIRED)
endif()
set(NIR_SLICERIGT_TESTS
  vtkSlicer${MODULE_NAME}PivotCalibrationTest
  vtkSlicer${MODULE_NAME}WatchdogTest
  vtkSlicer${MODULE_NAME}ConnectorTest
  )
if(SlicerIGT_FOUND)
  foreach(test ${NIR_SLICERIGT_TESTS})
    list(APPEND KIT_TEST_SRCS ${test}.cxx)
  endforeach()
  list(APPEND KIT_TEST_LIBRARIES vtkSlicerOpenIGTLinkIFModuleLogic vtkSlicerOpenIGTLinkIFModuleMRML
    vtkSlicerPivotCalibrationModuleLogic vtkSlicerWatchdogModuleLogic vtkSlicerWatchdogModuleMRML
    VTK::CommonSystem)  # vtkMRMLWatchdogNode.h includes vtkTimerLog.h
endif()

#-----------------------------------------------------------------------------
slicerMacroConfigureModuleCxxTestDriver(
  NAME ${KIT}
  SOURCES ${KIT_TEST_SRCS}
  TARGET_LIBRARIES ${KIT_TEST_LIBRARIES}
  WITH_VTK_DEBUG_LEAKS_CHECK
  WITH_VTK_ERROR_OUTPUT_CHECK
  )
target_compile_definitions(${KIT}CxxTests PRIVATE NIR_MODULE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/Data")
# As the logic (../../Logic/CMakeLists.txt): the project's static libraries list Debian's OpenIGTLink
# for `nirtrack serve`; linked as needed, the tests load only SlicerOpenIGTLink's, as Slicer does
# (scripts/test-slicer.sh checks the drivers' NEEDED libraries).
# Each test file compiled alone: their file-local helpers may share names (unity builds, scripts/test.sh).
set_target_properties(${KIT}CxxTests PROPERTIES UNITY_BUILD OFF)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  target_link_options(${KIT}CxxTests PRIVATE "LINKER:--as-needed")
endif()

#-----------------------------------------------------------------------------
simple_test(vtkSlicer${MODULE_NAME}LogicTest1)
simple_test(vtkSlicer${MODULE_NAME}NodeEventsTest)
simple_test(vtkSlicer${MODULE_NAME}TipTest)
simple_test(vtkSlicer${MODULE_NAME}SceneSaveTest)
simple_test(vtkSlicer${MODULE_NAME}LearnToolTest)
simple_test(vtkSlicer${MODULE_NAME}RigRefinementTest)
set_tests_properties(vtkSlicer${MODULE_NAME}RigRefinementTest PROPERTIES TIMEOUT 300)
if(SlicerIGT_FOUND)
  simple_test(vtkSlicer${MODULE_NAME}PivotCalibrationTest)
  simple_test(vtkSlicer${MODULE_NAME}WatchdogTest)
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  set(NIR_PYIGTL_PYTHON "${NIR_SOURCE_DIR}/.venv/bin/python" CACHE FILEPATH "Python with pyigtl (scripts/install-deps.sh's .venv)")
  add_test(NAME vtkSlicer${MODULE_NAME}ConnectorTest
    COMMAND ${NIR_PYIGTL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/run_connector_test.py $<TARGET_FILE:${KIT}CxxTests>)
  set_tests_properties(vtkSlicer${MODULE_NAME}ConnectorTest PROPERTIES TIMEOUT 180)
endif()
