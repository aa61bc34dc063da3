nir_add_stage(nir_evaluation DEPS nir_tracking nir_calibration nir_simulation nir_detection nir_recognition nir_reconstruction nir_geometry ${OpenCV_LIBS} nlohmann_json::nlohmann_json spdlog::spdlog)
