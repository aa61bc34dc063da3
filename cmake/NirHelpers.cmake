# nir_add_stage(NAME DEPS ... [TEST_DEPS ...]): one Logic/ stage folder as a static library.
# Sources are every *.cc in the folder except *_test.cc and *_benchmark.cc; tests are every *_test.cc,
# built into one GoogleTest executable NAME_tests registered with CTest; benchmarks *_benchmark.cc into
# NAME_benchmarks. Globbing keeps stages independent: adding a file touches no CMakeLists.
function(nir_add_stage name)
  cmake_parse_arguments(ARG "" "" "DEPS;TEST_DEPS" ${ARGN})
  file(GLOB all_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  set(lib_sources "")
  set(test_sources "")
  set(bench_sources "")
  foreach(src ${all_sources})
    if(src MATCHES "_test\\.cc$")
      list(APPEND test_sources ${src})
    elseif(src MATCHES "_benchmark\\.cc$")
      list(APPEND bench_sources ${src})
    else()
      list(APPEND lib_sources ${src})
    endif()
  endforeach()
  add_library(${name} STATIC ${lib_sources})
  target_include_directories(${name} PUBLIC ${NIR_SOURCE_DIR}/Logic)
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
  target_compile_definitions(${name} PUBLIC NIR_RESOURCES_DIR="${NIR_RESOURCES_DIR}")
  set_property(GLOBAL APPEND PROPERTY NIR_APP_LIBRARIES ${name})
  if(NIR_BUILD_TESTS AND test_sources)
    add_executable(${name}_tests ${test_sources})
    target_link_libraries(${name}_tests PRIVATE ${name} ${ARG_TEST_DEPS} GTest::gtest GTest::gtest_main)
    target_compile_definitions(${name}_tests PRIVATE
      NIR_TEST_DATA_DIR="${NIR_SOURCE_DIR}/Testing/Data"
      NIR_TEST_TMP_DIR="${CMAKE_BINARY_DIR}/test-tmp")
    gtest_discover_tests(${name}_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
  endif()
  if(NIR_BUILD_BENCHMARKS AND bench_sources)
    add_executable(${name}_benchmarks ${bench_sources})
    target_link_libraries(${name}_benchmarks PRIVATE ${name} ${ARG_TEST_DEPS} benchmark::benchmark
      benchmark::benchmark_main)
  endif()
endfunction()
