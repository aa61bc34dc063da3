# A hidden module that drives NIRTracker inside the real Slicer application (qSlicerNIRTrackerAppTestModule.h),
# built into a folder of its own and never installed, so that only the application test loads it.
set(MODULE_NAME NIRTrackerAppTest)
string(TOUPPER ${MODULE_NAME} MODULE_NAME_UPPER)

slicerMacroBuildLoadableModule(
  NAME ${MODULE_NAME}
  TITLE "NIRTracker application test"
  EXPORT_DIRECTIVE "Q_SLICER_QTMODULES_${MODULE_NAME_UPPER}_EXPORT"
  INCLUDE_DIRECTORIES ${NIR_SOURCE_DIR}/TrackerModule/Logic ${CMAKE_BINARY_DIR}/TrackerModule/Logic
    ${NIR_SOURCE_DIR}/Logic
  SRCS qSlicer${MODULE_NAME}Module.cxx qSlicer${MODULE_NAME}Module.h
  MOC_SRCS qSlicer${MODULE_NAME}Module.h
  TARGET_LIBRARIES vtkSlicerNIRTrackerModuleLogic
  NO_INSTALL
  )
set(NIR_APP_TEST_MODULE_DIR ${CMAKE_BINARY_DIR}/app-test-modules/${Slicer_QTLOADABLEMODULES_LIB_DIR})
set_target_properties(qSlicer${MODULE_NAME}Module PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${NIR_APP_TEST_MODULE_DIR}
  RUNTIME_OUTPUT_DIRECTORY ${NIR_APP_TEST_MODULE_DIR})
# Slicer_TARGETS (exported by Slicer_EXTENSION_GENERATE_CONFIG) is for what the extension ships.
get_property(nir_slicer_targets GLOBAL PROPERTY Slicer_TARGETS)
list(REMOVE_ITEM nir_slicer_targets qSlicer${MODULE_NAME}Module)
set_property(GLOBAL PROPERTY Slicer_TARGETS ${nir_slicer_targets})

find_package(Python3 COMPONENTS Interpreter REQUIRED)
set(nir_app_test_common
  --slicer ${Slicer_DIR}/Slicer
  --module-path ${CMAKE_BINARY_DIR}/${Slicer_QTLOADABLEMODULES_LIB_DIR}
  --test-module-path ${NIR_APP_TEST_MODULE_DIR})
# The module discovered, loaded, selected, started on the simulator, its nodes in the scene, stopped;
# a clean exit and a log without warnings or errors.
add_test(NAME nirAppTrackSimulator
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_app_test.py ${nir_app_test_common})
set_tests_properties(nirAppTrackSimulator PROPERTIES TIMEOUT 180 LABELS slicer-app)
