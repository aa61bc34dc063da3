# What the NIRTracker extension package carries besides the module (included from the top-level
# CMakeLists.txt in the Slicer_DIR build, before Slicer_EXTENSION_CPACK):
#   - the project's own libraries: static (nir_*), linked into the module's logic and widget
#     libraries, so nothing more to install;
#   - the shared libraries they need that Slicer does not ship: Aravis (and its libusb), OpenCV,
#     spdlog, fmt, yaml-cpp, Ceres (the rig refinement, with glog, gflags, SuiteSparse, LAPACK) ... found at install time from the module's own runtime dependencies
#     (file(GET_RUNTIME_DEPENDENCIES), CMake >= 3.16) and copied next to the module, where the
#     loader finds them ($ORIGIN, as SlicerExtensionCPackBundleFixup expects on Linux);
#   - Resources/ (tool definitions, rigs, simulated scenes) into the module's share folder.
# Libraries Slicer itself provides (Qt, VTK, ITK, its MRML and base libraries) and the C/C++ runtime
# are never copied: a second copy in Slicer's process would clash with Slicer's.
set(NIR_PACKAGED_LIBRARIES_REGEX
  "aravis|usb-1|opencv|spdlog|fmt|yaml|gio-2|gobject-2|glib-2|gmodule-2|ffi|pcre2|xml2|lzma|icu|tbb|gomp|jpeg|png|tiff|webp|openjp2|dc1394|gstreamer|gst|avcodec|avformat|avutil|swscale|swresample|ceres|glog|gflags|unwind|cholmod|spqr|cxsparse|libamd\\.|libcamd\\.|libccolamd|libcolamd|suitesparseconfig|metis|lapack|blas|atlas|gfortran|quadmath")
set(NIR_NOT_PACKAGED_REGEX
  "Qt5|vtk|ITK|MRML|Slicer|qMRML|CTK|ctk|libc\\.|libm\\.|libstdc|libgcc|ld-linux|libpthread|libdl|librt|libGL|libX|libxcb|libz\\.|OpenIGTLink|igtl")

if(NOT TARGET qSlicerNIRTrackerModule)
  return()
endif()
# The module's libraries find each other and the libraries copied beside them in the package from
# their own folder, wherever the package is unpacked (an extension installed by Slicer's Extensions
# Manager also has that folder on its library path; an unpacked package given as a module path has
# only this).
set_target_properties(qSlicerNIRTrackerModule vtkSlicerNIRTrackerModuleLogic PROPERTIES INSTALL_RPATH "$ORIGIN")
install(CODE "
  file(GET_RUNTIME_DEPENDENCIES
    LIBRARIES \$<TARGET_FILE:qSlicerNIRTrackerModule> \$<TARGET_FILE:vtkSlicerNIRTrackerModuleLogic>
    RESOLVED_DEPENDENCIES_VAR nir_resolved
    UNRESOLVED_DEPENDENCIES_VAR nir_unresolved
    PRE_EXCLUDE_REGEXES \"${NIR_NOT_PACKAGED_REGEX}\"
    POST_EXCLUDE_REGEXES \"${NIR_NOT_PACKAGED_REGEX}\")
  foreach(nir_library \${nir_resolved})
    if(nir_library MATCHES \"${NIR_PACKAGED_LIBRARIES_REGEX}\")
      file(INSTALL DESTINATION \"\${CMAKE_INSTALL_PREFIX}/${Slicer_INSTALL_QTLOADABLEMODULES_LIB_DIR}\"
        TYPE SHARED_LIBRARY FOLLOW_SYMLINK_CHAIN FILES \"\${nir_library}\")
    endif()
  endforeach()
  " COMPONENT RuntimeLibraries)
install(DIRECTORY ${NIR_RESOURCES_DIR}/Tools ${NIR_RESOURCES_DIR}/Rigs ${NIR_RESOURCES_DIR}/Scenes
  DESTINATION ${Slicer_INSTALL_QTLOADABLEMODULES_SHARE_DIR}/NIRTracker/Resources
  COMPONENT RuntimeLibraries)
