cmake_minimum_required(VERSION 3.16.3)
project(NIRTracker VERSION 0.1.0 LANGUAGES CXX)

# Three ways to configure (docs/slicer.md):
#   - plain: the libraries, nirtrack, the Qt widgets and their tests;
#   - -DSlicer_DIR=<Slicer build tree>: additionally a Slicer extension holding the NIRTracker module
#     (Slicer's Qt and VTK are used; EXTENSION_* metadata, packaging with Slicer_EXTENSION_CPACK);
#   - -DSlicerMRML_DIR=<slicer-sdk build-mrml.sh output>: the module logic and its Testing/Cxx tests
#     against real Slicer 5.2.2 MRML libraries (scripts/test-slicer.sh), without a Slicer build.
if(Slicer_DIR)
  # Slicer extension metadata (Slicer's Utilities/Templates/Extensions/Default/CMakeLists.txt).
  set(EXTENSION_NAME NIRTracker)
  # Where the extension index points users: the public repository the package is built from.
  set(NIR_REPOSITORY_URL "" CACHE STRING "public repository of NIRTracker (its web address)")
  if(NOT NIR_REPOSITORY_URL)
    message(FATAL_ERROR "A Slicer extension needs its homepage: give -DNIR_REPOSITORY_URL=<the web address "
      "of the repository this package is built from>")
  endif()
  set(EXTENSION_HOMEPAGE "${NIR_REPOSITORY_URL}/blob/main/docs/slicer.md")
  set(EXTENSION_CATEGORY "IGT")
  set(EXTENSION_CONTRIBUTORS "NIRTracker developers")
  set(EXTENSION_DESCRIPTION "Near-infrared stereo optical tracker for passive-marker tools: two monochrome cameras (Aravis GigE/USB3 Vision), a recorded sequence or a simulator; publishes <Tool>ToTracker and <Tool>TipTo<Tool> transforms with OpenIGTLinkIF's attributes, pivot calibration.")
  set(EXTENSION_ICONURL "${NIR_REPOSITORY_URL}/raw/main/TrackerModule/Resources/Icons/NIRTracker.png")
  # The module panel in Slicer (docs/slicer.md), then figures of the tracker's own output.
  set(EXTENSION_SCREENSHOTURLS "${NIR_REPOSITORY_URL}/raw/main/docs/images/slicer_module_panel.png ${NIR_REPOSITORY_URL}/raw/main/docs/images/pivot_calibration_widget.png ${NIR_REPOSITORY_URL}/raw/main/docs/images/accuracy_recognition.png")
  # OpenIGTLinkIF (SlicerOpenIGTLink) serves the module's transforms; SlicerIGT's modules use them.
  set(EXTENSION_DEPENDS "SlicerOpenIGTLink SlicerIGT")
  set(EXTENSION_BUILD_SUBDIRECTORY .)
  set(EXTENSION_README_FILE ${CMAKE_CURRENT_SOURCE_DIR}/README.md)
  find_package(Slicer REQUIRED)
  include(${Slicer_USE_FILE})
  set(EXTENSION_LICENSE_FILE ${Slicer_LICENSE_FILE})  # the project ships no licence file of its own yet
endif()

# Optional layers.
option(NIR_BUILD_WIDGETS "Build the Qt5 widgets (pivot calibration, tracker status)" ON)
# The extension is the module: a Slicer build leaves nirtrack to the plain build unless asked.
if(Slicer_DIR)
  option(NIR_BUILD_APPS "Build the nirtrack command-line program" OFF)
else()
  option(NIR_BUILD_APPS "Build the nirtrack command-line program" ON)
endif()
option(NIR_WITH_ARAVIS "Build Aravis (GigE / USB3 Vision) camera capture" ON)
option(NIR_BUILD_TESTS "Build unit tests" ON)
option(NIR_BUILD_BENCHMARKS "Build Google Benchmark micro-benchmarks" ON)
# Hardening builds (scripts/test-hardening.sh, docs/reliability.md). NIR_SANITIZE instruments every
# target, e.g. "address,undefined" or "thread". NIR_FUZZ (clang only) builds the harnesses in
# Testing/Fuzz and adds libFuzzer's coverage instrumentation to the code they parse with.
set(NIR_SANITIZE "" CACHE STRING "Sanitizers for every target: address,undefined | thread | empty")
option(NIR_FUZZ "Build the libFuzzer harnesses in Testing/Fuzz (clang)" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-Wall -Wextra -Wno-unused-parameter)
endif()

if(NIR_SANITIZE)
  add_compile_options(-fsanitize=${NIR_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${NIR_SANITIZE})
  if(NIR_SANITIZE MATCHES "undefined")
    # Every UB report is an error (not a warning the run goes past).
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
endif()
if(NIR_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "NIR_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(NirHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d highgui aruco)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(Ceres REQUIRED)  # bundle adjustment of the rig (Calibration/rig_refinement.h)
find_package(Threads REQUIRED)
find_package(OpenIGTLink REQUIRED PATHS /usr/lib/openigtlink)
find_package(VTK COMPONENTS CommonCore RenderingCore RenderingOpenGL2 InteractionStyle IOImage
  FiltersSources RenderingFreeType QUIET)
# Debian's VTK::InteractionStyle links VTK::mpi, which names MPI::MPI_C: found here, at top level, so
# that the target is visible in every folder below (in a Slicer build find_package(Slicer) has already
# found it, with the C language Debian's ITK needs).
if(VTK_FOUND AND NOT TARGET MPI::MPI_C)
  enable_language(C)
  find_package(MPI COMPONENTS C QUIET)
endif()

if(NIR_WITH_ARAVIS)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(ARAVIS IMPORTED_TARGET aravis-0.8)
  if(NOT ARAVIS_FOUND)
    message(STATUS "Aravis not found: camera capture is skipped")
    set(NIR_WITH_ARAVIS OFF)
  endif()
endif()

if(NIR_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(NIR_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(NOT benchmark_FOUND)
    set(NIR_BUILD_BENCHMARKS OFF)
  endif()
endif()

set(NIR_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(NIR_RESOURCES_DIR ${CMAKE_CURRENT_SOURCE_DIR}/Resources)

add_subdirectory(Logic)
if(NIR_BUILD_APPS)
  add_subdirectory(Apps)
endif()

if(NIR_BUILD_WIDGETS)
  find_package(Qt5 COMPONENTS Widgets Test QUIET)
  if(Qt5_FOUND AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/Widgets/CMakeLists.txt)
    add_subdirectory(Widgets)
  else()
    message(STATUS "Qt5 not found: widgets are skipped")
  endif()
endif()

if(Slicer_DIR)
  add_subdirectory(TrackerModule)
  include(NirSlicerExtensionPackaging)  # cmake/: Aravis, OpenCV, ... into the extension package
  nir_add_static_libraries_to_slicer_targets(${NIR_SOURCE_DIR}/Logic ${NIR_SOURCE_DIR}/Widgets)
  include(${Slicer_EXTENSION_GENERATE_CONFIG})
  include(${Slicer_EXTENSION_CPACK})
elseif(SlicerMRML_DIR)
  # Slicer module logic + its C++ tests against real Slicer 5.2.2 MRML libraries (slicer-sdk README):
  #   cmake -S . -B build-mrml -G Ninja $(../shared/slicer-sdk/build-mrml.sh)
  find_package(SlicerMRML 5.2.2 REQUIRED)      # after the project's own find_package(VTK)
  enable_testing()
  set(BUILD_TESTING ON)
  set(MODULE_NAME NIRTracker)
  set(MODULE_TITLE "NIR Tracker")
  string(TOUPPER ${MODULE_NAME} MODULE_NAME_UPPER)
  set(BUILD_SHARED_LIBS ON)                      # as UseSlicer.cmake: module libraries are shared
  add_subdirectory(TrackerModule/Logic)          # SlicerMacroBuildModuleLogic -> vtkSlicerNIRTrackerModuleLogic
  unset(BUILD_SHARED_LIBS)
  SlicerMRML_loadable_module_standin(NAME ${MODULE_NAME}
    SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/TrackerModule
    BINARY_DIR ${CMAKE_CURRENT_BINARY_DIR}/TrackerModule
    INCLUDE_DIRECTORIES                          # = MODULE_INCLUDE_DIRECTORIES of TrackerModule/
      ${CMAKE_CURRENT_SOURCE_DIR}/TrackerModule/Logic ${CMAKE_CURRENT_BINARY_DIR}/TrackerModule/Logic
      ${NIR_SOURCE_DIR}/Widgets ${NIR_SOURCE_DIR}/Logic)
  add_subdirectory(TrackerModule/Testing)        # qSlicerNIRTrackerModuleCxxTests + ctest tests
else()
  message(STATUS "Slicer_DIR not given: the Slicer module (TrackerModule/) is skipped")
endif()

# Unity builds (-DCMAKE_UNITY_BUILD=ON: scripts/test.sh and the hardening stage's builds): sources whose
# file-local helpers share a name with a neighbour's are compiled alone, and so is run_publishers.cc:
# the Slicer module's logic links nir_session for the run setup only, and a unity object holding both
# would pull the OpenIGTLink server, and libOpenIGTLink, into Slicer's process.
if(CMAKE_UNITY_BUILD AND NOT CMAKE_VERSION VERSION_LESS 3.18)
  foreach(src Logic/Simulation/scene_motion.cc Logic/Sequence/plus_sequence_file.cc Logic/Session/run_publishers.cc)
    get_filename_component(src_dir ${src} DIRECTORY)
    set_source_files_properties(${src} DIRECTORY ${src_dir} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
  endforeach()
endif()

if(NIR_BUILD_TESTS AND NIR_BUILD_APPS)
  add_subdirectory(Testing)  # drives nirtrack
endif()
if(NIR_FUZZ)
  add_subdirectory(Testing/Fuzz)
endif()

# A .cc file under Logic/<Stage>/ that no target lists fails the configure step.
nir_check_stage_sources()
