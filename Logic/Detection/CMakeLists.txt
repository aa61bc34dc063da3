nir_add_library(nir_detection
  SOURCES blob_marker_detector.cc detection_overlay.cc detector_input.cc marker_detector.cc
    marker_observation.cc marker_size.cc paper_marker_detector.cc scanline_fill.cc threshold_scan.cc
  PUBLIC nir_geometry opencv_core
  PRIVATE opencv_imgproc)
nir_add_tests(nir_detection_tests
  SOURCES blob_marker_detector_test.cc detection_overlay_test.cc paper_marker_detector_test.cc
    scanline_fill_test.cc threshold_scan_test.cc
  LINKS nir_detection nir_testing opencv_imgproc)
nir_add_benchmarks(nir_detection_benchmarks
  SOURCES detection_benchmark.cc
  LINKS nir_detection nir_testing)
