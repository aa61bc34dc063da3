# Helpers for the Logic/ stage libraries. Sources are listed explicitly in each stage's CMakeLists.txt;
# nir_check_stage_sources (called once at the end of the top-level CMakeLists.txt) fails the configure
# step when a .cc file under Logic/<Stage>/ belongs to no target, so a file is never silently dropped.

# nir_add_library(NAME SOURCES ... [PUBLIC deps...] [PRIVATE deps...]): one stage as a static library.
# Headers are included as "Stage/file.h" from Logic/. PUBLIC holds what the stage's headers include,
# PRIVATE what only its sources use.
function(nir_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  _nir_declare_sources(${ARG_SOURCES})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${NIR_SOURCE_DIR}/Logic)
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE})
  target_compile_definitions(${name} PUBLIC NIR_RESOURCES_DIR="${NIR_RESOURCES_DIR}")
endfunction()

# nir_add_tests(NAME SOURCES ... LINKS ... [SHARED_SETUP_SUITES suite...]): the stage's *_test.cc files
# as one GoogleTest executable, each test registered with CTest (label unit). A suite in
# SHARED_SETUP_SUITES computes its data once in SetUpTestSuite: it is registered as one CTest test
# (one process), so that the setup runs once and not once per test.
function(nir_add_tests name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINKS;SHARED_SETUP_SUITES" ${ARGN})
  _nir_declare_sources(${ARG_SOURCES})
  if(NOT NIR_BUILD_TESTS)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LINKS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE NIR_TEST_TMP_DIR="${CMAKE_BINARY_DIR}/test-tmp"
    NIR_TEST_DATA_DIR="${NIR_SOURCE_DIR}/Testing/Data"  # real files from other projects (Testing/Data/README.md)
    NIR_TEST_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/testdata")  # the stage's golden files (Testing/golden_file.h)
  set(filter "")
  foreach(suite ${ARG_SHARED_SETUP_SUITES})
    add_test(NAME ${suite} COMMAND ${name} --gtest_filter=${suite}.*)
    # COST: CTest starts it first where it has no timings yet (a fresh build), so that the longest
    # test does not run alone at the end of a parallel run.
    set_tests_properties(${suite} PROPERTIES LABELS unit COST 1000)
    string(APPEND filter ":${suite}.*")
  endforeach()
  if(filter)
    string(SUBSTRING "${filter}" 1 -1 filter)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${filter}" PROPERTIES LABELS unit)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
  endif()
endfunction()

# nir_add_benchmarks(NAME SOURCES ... LINKS ...): the stage's *_benchmark.cc files as one Google
# Benchmark program.
function(nir_add_benchmarks name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINKS" ${ARGN})
  _nir_declare_sources(${ARG_SOURCES})
  if(NOT NIR_BUILD_BENCHMARKS)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LINKS} benchmark::benchmark benchmark::benchmark_main)
endfunction()

# Records SOURCES as declared (whether or not tests and benchmarks are built) for the orphan check.
function(_nir_declare_sources)
  foreach(src ${ARGN})
    get_filename_component(abs ${src} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
    set_property(GLOBAL APPEND PROPERTY NIR_DECLARED_SOURCES ${abs})
  endforeach()
endfunction()

# Every target defined in DIR and the folders below it.
function(_nir_collect_targets dir out)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub ${subdirs})
    _nir_collect_targets(${sub} sub_targets)
    list(APPEND targets ${sub_targets})
  endforeach()
  set(${out} ${targets} PARENT_SCOPE)
endfunction()

# Fails with one line per orphan when a Logic/<Stage>/*.cc file is in no target's sources (a file a
# merge added to a folder without adding it to that folder's CMakeLists.txt).
function(nir_check_stage_sources)
  _nir_collect_targets(${NIR_SOURCE_DIR} targets)
  get_property(used GLOBAL PROPERTY NIR_DECLARED_SOURCES)
  foreach(target ${targets})
    get_target_property(type ${target} TYPE)
    if(type STREQUAL "INTERFACE_LIBRARY" OR type STREQUAL "UTILITY")
      continue()
    endif()
    get_target_property(sources ${target} SOURCES)
    get_target_property(source_dir ${target} SOURCE_DIR)
    foreach(src ${sources})
      get_filename_component(abs ${src} ABSOLUTE BASE_DIR ${source_dir})
      list(APPEND used ${abs})
    endforeach()
  endforeach()
  file(GLOB stage_sources ${NIR_SOURCE_DIR}/Logic/*/*.cc)
  set(orphans "")
  foreach(src ${stage_sources})
    list(FIND used ${src} index)
    if(index EQUAL -1)
      file(RELATIVE_PATH rel ${NIR_SOURCE_DIR} ${src})
      list(APPEND orphans ${rel})
    endif()
  endforeach()
  if(orphans)
    list(JOIN orphans "\n  " orphan_lines)
    message(FATAL_ERROR "These files are in no target; add each to the SOURCES of its folder's "
      "CMakeLists.txt (library, tests or benchmarks):\n  ${orphan_lines}")
  endif()
endfunction()

# Slicer_EXTENSION_GENERATE_CONFIG exports every target in the global Slicer_TARGETS list
# (export(TARGETS ...), Slicer's CMake/SlicerExtensionGenerateConfig.cmake), and export() refuses a
# target that links a library outside the set. The module's libraries link the project's static
# libraries (Logic/, Widgets/), so those join the set; the libraries they import (OpenCV, Aravis, ...)
# are named, not exported.
function(nir_add_static_libraries_to_slicer_targets)
  foreach(dir ${ARGN})
    _nir_collect_targets(${dir} targets)
    foreach(target ${targets})
      get_target_property(type ${target} TYPE)
      if(type STREQUAL "STATIC_LIBRARY")
        set_property(GLOBAL APPEND PROPERTY Slicer_TARGETS ${target})
      endif()
    endforeach()
  endforeach()
endfunction()
