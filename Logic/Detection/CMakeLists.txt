nir_add_stage(nir_detection DEPS nir_geometry ${OpenCV_LIBS} TEST_DEPS nir_simulation)
