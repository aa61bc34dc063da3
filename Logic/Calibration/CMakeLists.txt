nir_add_stage(nir_calibration DEPS nir_geometry nir_sequence ${OpenCV_LIBS} TEST_DEPS nir_simulation)
