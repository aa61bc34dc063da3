# What tests, benchmarks and `nirtrack bench` share, kept out of the libraries the tracker ships:
# synthetic detections and recognition scenes, rendered marker views, detection and recognition timing,
# the recognition protocol, the streaming latency measurement, and header-only test helpers
# (rendered_views.h, test_marker_image.h, recognition_test_scenes.h, calibration_test_support.h; the
# last two include GoogleTest and are for tests only).
nir_add_library(nir_testing
  SOURCES detection_timing.cc latency_measurement.cc moving_frames.cc recognition_protocol.cc
    recognition_timing.cc synthetic_detections.cc tracking_timing.cc
  PUBLIC nir_tracking nir_reconstruction nir_recognition nir_detection nir_simulation nir_calibration
    nir_sequence nir_geometry opencv_core opencv_imgproc
  PRIVATE nir_session nir_streaming opencv_features2d nlohmann_json::nlohmann_json)
nir_add_tests(nir_testing_tests
  SOURCES recognition_protocol_test.cc
  LINKS nir_testing)
