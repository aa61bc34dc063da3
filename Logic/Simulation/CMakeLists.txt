# simulated_target renders a Calibration/ target, so Simulation sits above Calibration.
nir_add_library(nir_simulation
  SOURCES checkerboard_renderer.cc checkerboard_sequence.cc lens_ray_cache.cc rig_motion.cc scene.cc scene_motion.cc
    sensor_model.cc simulated_source.cc simulated_target.cc sphere_renderer.cc stereo_simulator.cc
  PUBLIC nir_calibration nir_capture nir_sequence nir_geometry opencv_core nlohmann_json::nlohmann_json
  PRIVATE opencv_imgproc opencv_aruco)
nir_add_tests(nir_simulation_tests
  SOURCES checkerboard_renderer_test.cc lens_ray_cache_test.cc rig_motion_test.cc scene_test.cc sphere_renderer_test.cc
    stereo_simulator_test.cc textured_board_test.cc
  LINKS nir_simulation opencv_imgproc opencv_calib3d)
nir_add_benchmarks(nir_simulation_benchmarks
  SOURCES simulation_benchmark.cc
  LINKS nir_simulation)
