# The pivot test of Cxx/ against SlicerIGT 81d44301 (2024-08-23), whose Pivot Calibration skips
# samples marked OpenIGTLink.TransformValid != 1 (build-igt.sh -p 2024). Its own driver, and its own
# folder, so that this build's imported targets (same names as Cxx/'s) and libraries never meet the
# 2023 build's.
set(SlicerIGT_DIR ${NIR_SLICERIGT_2024_DIR})
unset(OpenIGTLink_FOUND)  # as in ../Cxx: SlicerOpenIGTLink's OpenIGTLink, not the project's
find_package(SlicerIGT REQUIRED)
if(NOT SlicerIGT_PIVOT_CALIBRATION_VERSION STREQUAL "2024")
  message(FATAL_ERROR "NIR_SLICERIGT_2024_DIR (${NIR_SLICERIGT_2024_DIR}) holds PivotCalibration "
    "${SlicerIGT_PIVOT_CALIBRATION_VERSION}, not 2024: build it with build-igt.sh -p 2024")
endif()
set(KIT qSlicer${MODULE_NAME}ModuleSlicerIGT2024)
# The driver macro links a target named as the driver: the module, as ../Cxx's does.
add_library(${KIT} INTERFACE)
target_link_libraries(${KIT} INTERFACE qSlicer${MODULE_NAME}Module)
slicerMacroConfigureModuleCxxTestDriver(
  NAME ${KIT}
  SOURCES vtkSlicer${MODULE_NAME}PivotCalibrationTest.cxx
  TARGET_LIBRARIES vtkSlicer${MODULE_NAME}ModuleLogic vtkSlicerPivotCalibrationModuleLogic
  INCLUDE_DIRECTORIES ${CMAKE_CURRENT_SOURCE_DIR}/../Cxx
  WITH_VTK_DEBUG_LEAKS_CHECK
  WITH_VTK_ERROR_OUTPUT_CHECK
  )
target_compile_definitions(${KIT}CxxTests PRIVATE NIR_SLICERIGT_2024
  NIR_MODULE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../Cxx/Data")
# Each test file compiled alone: their file-local helpers may share names (unity builds, scripts/test.sh).
set_target_properties(${KIT}CxxTests PROPERTIES UNITY_BUILD OFF)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  target_link_options(${KIT}CxxTests PRIVATE "LINKER:--as-needed")  # as ../Cxx
endif()
add_test(NAME vtkSlicer${MODULE_NAME}PivotCalibration2024Test
  COMMAND ${KIT}CxxTests vtkSlicer${MODULE_NAME}PivotCalibrationTest)
