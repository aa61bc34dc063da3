nir_add_stage(nir_calibration DEPS nir_geometry nir_sequence nir_simulation ${OpenCV_LIBS})
