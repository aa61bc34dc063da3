project(vtkSlicer${MODULE_NAME}ModuleLogic)

set(KIT ${PROJECT_NAME})

set(${KIT}_EXPORT_DIRECTIVE "VTK_SLICER_${MODULE_NAME_UPPER}_MODULE_LOGIC_EXPORT")

set(${KIT}_INCLUDE_DIRECTORIES
  ${NIR_SOURCE_DIR}/Logic
  )

set(${KIT}_SRCS
  vtkSlicer${MODULE_NAME}Logic.cxx
  vtkSlicer${MODULE_NAME}Logic.h
  )

# The run setup and the pipeline (capture -> detection -> recognition -> pose). No OpenIGTLink
# server: inside Slicer, OpenIGTLinkIF's connector node serves the module's nodes (docs/slicer.md).
set(${KIT}_TARGET_LIBRARIES
  nir_session
  nir_tracking
  nlohmann_json::nlohmann_json
  )

#-----------------------------------------------------------------------------
SlicerMacroBuildModuleLogic(
  NAME ${KIT}
  EXPORT_DIRECTIVE ${${KIT}_EXPORT_DIRECTIVE}
  INCLUDE_DIRECTORIES ${${KIT}_INCLUDE_DIRECTORIES}
  SRCS ${${KIT}_SRCS}
  TARGET_LIBRARIES ${${KIT}_TARGET_LIBRARIES}
  )

# Only the libraries the logic calls are loaded with it: nir_session's static archive lists
# libOpenIGTLink (for `nirtrack serve`), which must not enter Slicer's process beside
# SlicerOpenIGTLink's own copy (scripts/test-slicer.sh checks the library's NEEDED entries).
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  target_link_options(${KIT} PRIVATE "LINKER:--as-needed")
endif()
# nir_session lives inside this library and is no part of its interface: Slicer's macro links
# transitively, and whatever linked the logic (the module, its tests) would then link nir_session's
# own dependencies, Debian's OpenIGTLink among them, beside SlicerOpenIGTLink's.
get_target_property(nir_logic_interface ${KIT} INTERFACE_LINK_LIBRARIES)
list(REMOVE_ITEM nir_logic_interface nir_session)
set_property(TARGET ${KIT} PROPERTY INTERFACE_LINK_LIBRARIES ${nir_logic_interface})
