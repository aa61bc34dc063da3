nir_add_stage(nir_streaming DEPS nir_geometry ${OpenIGTLink_LIBRARIES} Threads::Threads spdlog::spdlog)
target_include_directories(nir_streaming PUBLIC ${OpenIGTLink_INCLUDE_DIRS})
target_link_directories(nir_streaming PUBLIC ${OpenIGTLink_LIBRARY_DIRS})
