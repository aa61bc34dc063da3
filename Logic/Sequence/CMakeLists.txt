nir_add_stage(nir_sequence DEPS nir_geometry ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
