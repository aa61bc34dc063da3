# OpenIGTLink is not a CMake target: its include folder and library are named here. Its headers stay
# out of this stage's headers, so users of the server do not see them.
nir_add_library(nir_streaming
  SOURCES igtl_header_v2.cc live_recorder.cc openigtlink_server.cc plus_commands.cc tracker_messages.cc
  PUBLIC nir_sequence nir_geometry nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE ${OpenIGTLink_LIBRARIES} spdlog::spdlog)
target_include_directories(nir_streaming PRIVATE ${OpenIGTLink_INCLUDE_DIRS})
target_link_directories(nir_streaming PUBLIC ${OpenIGTLink_LIBRARY_DIRS})
nir_add_tests(nir_streaming_tests
  SOURCES igtl_header_v2_test.cc live_recorder_test.cc openigtlink_server_test.cc plus_commands_test.cc
  LINKS nir_streaming nir_tracking nir_simulation nir_sequence ${OpenIGTLink_LIBRARIES})
if(TARGET nir_streaming_tests)
  target_include_directories(nir_streaming_tests PRIVATE ${OpenIGTLink_INCLUDE_DIRS})
endif()
nir_add_benchmarks(nir_streaming_benchmarks
  SOURCES streaming_latency_benchmark.cc
  LINKS nir_streaming nir_tracking nir_testing)
