nir_add_library(nir_evaluation
  SOURCES calibrated_rig.cc chart.cc dynamic_accuracy_experiment.cc error_statistics.cc evaluation.cc
    evaluation_arm.cc evaluation_report.cc plain_centroid_detector.cc pose_sampling.cc
    pose_sequence_motion.cc recognition_experiment.cc replay_scene.cc stability_experiment.cc
    static_accuracy_experiment.cc
  PUBLIC nir_tracking nir_calibration nir_simulation nir_detection nir_recognition nir_reconstruction
    nir_geometry opencv_core nlohmann_json::nlohmann_json
  PRIVATE opencv_imgcodecs opencv_imgproc spdlog::spdlog fmt::fmt)
nir_add_tests(nir_evaluation_tests
  SOURCES chart_test.cc evaluation_report_test.cc evaluation_test.cc
  LINKS nir_evaluation opencv_imgcodecs
  SHARED_SETUP_SUITES ReducedEvaluation)
