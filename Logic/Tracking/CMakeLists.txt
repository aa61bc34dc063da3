nir_add_library(nir_tracking
  SOURCES detection_windows.cc frame_processor.cc metrics.cc pipeline.cc rig_health.cc rig_refinement_control.cc serve_config.cc tool_status.cc
  PUBLIC nir_reconstruction nir_recognition nir_detection nir_capture nir_sequence nir_geometry
    nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE nir_calibration spdlog::spdlog fmt::fmt)
nir_add_tests(nir_tracking_tests
  SOURCES axis_tool_tracking_test.cc detection_windows_test.cc frame_processor_test.cc latest_frame_buffer_test.cc latest_pose_buffer_test.cc
    metrics_test.cc pipeline_test.cc rig_health_test.cc rig_refinement_control_test.cc serve_config_test.cc tool_status_test.cc
  LINKS nir_tracking nir_simulation nir_testing)
nir_add_benchmarks(nir_tracking_benchmarks
  SOURCES recognition_benchmark.cc
  LINKS nir_tracking nir_simulation nir_testing)
