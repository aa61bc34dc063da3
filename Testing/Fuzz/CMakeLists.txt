# libFuzzer harnesses, one per parser and per byte stream that comes from outside (docs/reliability.md).
# Built with -DNIR_FUZZ=ON (clang), usually together with -DNIR_SANITIZE=address,undefined.
# scripts/test-hardening.sh fuzzes each one for a bounded time; CTest replays every seed and every kept
# finding (regressions/) once per harness.
set(NIR_FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR})

# Coverage instrumentation (libFuzzer's guidance) where the harnesses parse: the stages that read files
# and bytes from outside, and the scene parser. Not in the compute-heavy stages (rendering, detection,
# recognition, evaluation): its comparison tracing made their tests in the same ASan+UBSan build four
# times slower, and no harness needs guidance there (ASan and UBSan still check them).
foreach(lib nir_geometry nir_sequence nir_streaming nir_tracking nir_calibration)
  target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
endforeach()
# A source with its own options is compiled outside the unity batches.
set_source_files_properties(${NIR_SOURCE_DIR}/Logic/Simulation/scene.cc ${NIR_SOURCE_DIR}/Logic/Simulation/scene_motion.cc
  DIRECTORY ${NIR_SOURCE_DIR}/Logic/Simulation PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)

# nir_add_fuzzer(NAME SOURCE LIBRARIES... [DEFINE D]): harness NAME, its seeds corpus/NAME, its kept
# findings regressions/NAME, its dictionary dict/NAME.dict (when there is one).
function(nir_add_fuzzer name source)
  cmake_parse_arguments(ARG "" "DEFINE" "" ${ARGN})
  add_executable(${name} ${source})
  target_include_directories(${name} PRIVATE ${NIR_FUZZ_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_UNPARSED_ARGUMENTS})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer-no-link)  # the harness's own splitting too
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  if(ARG_DEFINE)
    target_compile_definitions(${name} PRIVATE ${ARG_DEFINE})
  endif()
  set_property(GLOBAL APPEND PROPERTY NIR_FUZZERS ${name})
  file(GLOB inputs CONFIGURE_DEPENDS ${NIR_FUZZ_DIR}/corpus/${name}/* ${NIR_FUZZ_DIR}/regressions/${name}/*)
  if(NIR_BUILD_TESTS AND inputs)
    # Each input once (libFuzzer runs the files it is given and stops): seeds and kept findings.
    add_test(NAME fuzz_replay_${name} COMMAND ${name} ${inputs})
    set_tests_properties(fuzz_replay_${name} PROPERTIES LABELS fuzz
      ENVIRONMENT "NIR_FUZZ_TMP=${CMAKE_BINARY_DIR}/test-tmp" TIMEOUT 300)
  endif()
endfunction()

nir_add_fuzzer(fuzz_rig_yaml fuzz_rig_file.cc nir_geometry)
nir_add_fuzzer(fuzz_rig_json fuzz_rig_file.cc nir_geometry DEFINE NIR_FUZZ_RIG_JSON)
nir_add_fuzzer(fuzz_tool_definition fuzz_tool_definition.cc nir_geometry)
nir_add_fuzzer(fuzz_scene fuzz_scene.cc nir_simulation)
nir_add_fuzzer(fuzz_serve_config fuzz_serve_config.cc nir_tracking)
nir_add_fuzzer(fuzz_sequence_images fuzz_sequence_images.cc nir_sequence nir_detection)
nir_add_fuzzer(fuzz_timestamps_csv fuzz_timestamps_csv.cc nir_sequence)
nir_add_fuzzer(fuzz_tracking_jsonl fuzz_tracking_jsonl.cc nir_sequence)
nir_add_fuzzer(fuzz_pivot_input fuzz_pivot_input.cc nir_calibration)
nir_add_fuzzer(fuzz_igtl_messages fuzz_igtl_messages.cc nir_streaming ${OpenIGTLink_LIBRARIES})
# It unpacks message contents with libopenigtlink itself, whose headers nir_streaming keeps private.
target_include_directories(fuzz_igtl_messages PRIVATE ${OpenIGTLink_INCLUDE_DIRS})
nir_add_fuzzer(fuzz_serve_client fuzz_serve_client.cc nir_streaming)

get_property(nir_fuzzers GLOBAL PROPERTY NIR_FUZZERS)
add_custom_target(nir_fuzzers DEPENDS ${nir_fuzzers})
