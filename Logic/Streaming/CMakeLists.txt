nir_add_stage(nir_streaming DEPS nir_tracking nir_sequence nir_geometry ${OpenIGTLink_LIBRARIES} Threads::Threads spdlog::spdlog
  TEST_DEPS nir_simulation)
target_include_directories(nir_streaming PUBLIC ${OpenIGTLink_INCLUDE_DIRS})
target_link_directories(nir_streaming PUBLIC ${OpenIGTLink_LIBRARY_DIRS})
