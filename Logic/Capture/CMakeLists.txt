nir_add_stage(nir_capture DEPS nir_sequence)
