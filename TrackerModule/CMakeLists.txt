# NIRTracker: Slicer loadable module (Slicer's Utilities/Templates/Modules/Loadable layout). Built
# only when Slicer_DIR is given: the top-level CMakeLists.txt then finds Slicer (its Qt and VTK), sets
# the extension's metadata and packages it. Everything MRML-free it uses lives in Logic/ (nir_session,
# nir_tracking) and Widgets/ (nir_widgets) of this project and is tested without Slicer; the logic
# and its Testing/Cxx tests also run against real Slicer MRML libraries (scripts/test-slicer.sh).

#-----------------------------------------------------------------------------
set(MODULE_NAME NIRTracker)
set(MODULE_TITLE "NIR Tracker")
string(TOUPPER ${MODULE_NAME} MODULE_NAME_UPPER)

#-----------------------------------------------------------------------------
add_subdirectory(Logic)

#-----------------------------------------------------------------------------
set(MODULE_EXPORT_DIRECTIVE "Q_SLICER_QTMODULES_${MODULE_NAME_UPPER}_EXPORT")

set(MODULE_INCLUDE_DIRECTORIES
  ${CMAKE_CURRENT_SOURCE_DIR}/Logic
  ${CMAKE_CURRENT_BINARY_DIR}/Logic
  ${NIR_SOURCE_DIR}/Widgets
  ${NIR_SOURCE_DIR}/Logic
  )

set(MODULE_SRCS
  qSlicer${MODULE_NAME}Module.cxx
  qSlicer${MODULE_NAME}Module.h
  qSlicer${MODULE_NAME}ModuleWidget.cxx
  qSlicer${MODULE_NAME}ModuleWidget.h
  )

set(MODULE_MOC_SRCS
  qSlicer${MODULE_NAME}Module.h
  qSlicer${MODULE_NAME}ModuleWidget.h
  )

set(MODULE_UI_SRCS
  Resources/UI/qSlicer${MODULE_NAME}ModuleWidget.ui
  )

set(MODULE_TARGET_LIBRARIES
  vtkSlicer${MODULE_NAME}ModuleLogic
  nir_widgets
  )

set(MODULE_RESOURCES
  Resources/qSlicer${MODULE_NAME}Module.qrc
  )

#-----------------------------------------------------------------------------
slicerMacroBuildLoadableModule(
  NAME ${MODULE_NAME}
  TITLE ${MODULE_TITLE}
  EXPORT_DIRECTIVE ${MODULE_EXPORT_DIRECTIVE}
  INCLUDE_DIRECTORIES ${MODULE_INCLUDE_DIRECTORIES}
  SRCS ${MODULE_SRCS}
  MOC_SRCS ${MODULE_MOC_SRCS}
  UI_SRCS ${MODULE_UI_SRCS}
  TARGET_LIBRARIES ${MODULE_TARGET_LIBRARIES}
  RESOURCES ${MODULE_RESOURCES}
  WITH_GENERIC_TESTS
  )

#-----------------------------------------------------------------------------
if(BUILD_TESTING)
  # Slicer's generic module and widget tests create a Slicer application: headless, with Qt's
  # offscreen platform, so that they run where no display is (CI).
  foreach(generic_test qSlicer${MODULE_NAME}ModuleGenericTest qSlicer${MODULE_NAME}ModuleWidgetGenericTest)
    if(TEST ${generic_test})
      set_property(TEST ${generic_test} APPEND PROPERTY ENVIRONMENT QT_QPA_PLATFORM=offscreen)
    endif()
  endforeach()
  add_subdirectory(Testing)
endif()
