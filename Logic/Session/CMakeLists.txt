# The run every front end shares: source, rig, tools and options (run_setup), and the wiring of a
# pipeline to its publishers (run_publishers).
nir_add_library(nir_session
  SOURCES local_publishers.cc run_publishers.cc run_setup.cc
  PUBLIC nir_tracking nir_capture nir_sequence nir_geometry
  PRIVATE nir_streaming nir_simulation)
nir_add_tests(nir_session_tests
  SOURCES local_publishers_test.cc run_setup_test.cc
  LINKS nir_session nir_simulation nir_streaming nir_tracking)
