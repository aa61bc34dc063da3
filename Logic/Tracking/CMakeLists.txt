nir_add_stage(nir_tracking DEPS nir_reconstruction nir_recognition nir_detection nir_capture nir_sequence nir_geometry Threads::Threads spdlog::spdlog TEST_DEPS nir_simulation)
