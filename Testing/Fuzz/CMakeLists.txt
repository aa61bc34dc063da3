# libFuzzer harnesses, one per parser and per byte stream that comes from outside (docs/reliability.md).
# Built with -DNIR_FUZZ=ON (clang): every library is compiled with -fsanitize=fuzzer-no-link (coverage),
# usually together with -DNIR_SANITIZE=address,undefined. scripts/test-hardening.sh fuzzes each one for a
# bounded time; CTest replays every seed and every kept finding (regressions/) once per harness.
set(NIR_FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR})

# nir_add_fuzzer(NAME SOURCE LIBRARIES... [DEFINE D]): harness NAME, its seeds corpus/NAME, its kept
# findings regressions/NAME, its dictionary dict/NAME.dict (when there is one).
function(nir_add_fuzzer name source)
  cmake_parse_arguments(ARG "" "DEFINE" "" ${ARGN})
  add_executable(${name} ${source})
  target_include_directories(${name} PRIVATE ${NIR_FUZZ_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_UNPARSED_ARGUMENTS})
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
nir_add_fuzzer(fuzz_igtl_messages fuzz_igtl_messages.cc nir_streaming)
nir_add_fuzzer(fuzz_serve_client fuzz_serve_client.cc nir_streaming)

get_property(nir_fuzzers GLOBAL PROPERTY NIR_FUZZERS)
add_custom_target(nir_fuzzers DEPENDS ${nir_fuzzers})
