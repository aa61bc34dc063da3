# The run every front end shares: source, rig, tools and options (run_setup), and the wiring of a
# pipeline to its publishers (run_publishers).
nir_add_stage(nir_session DEPS nir_tracking nir_streaming nir_simulation nir_capture nir_sequence nir_geometry)
