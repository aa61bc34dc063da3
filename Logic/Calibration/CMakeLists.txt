nir_add_library(nir_calibration
  SOURCES axis_pivot_calibration.cc calibration_outcome.cc calibration_target.cc charuco_detection.cc pivot_calibration.cc pose_file.cc
    pose_input_filter.cc rig_refinement.cc spin_calibration.cc stereo_calibration.cc tool_learning.cc
    tool_learning_session.cc live_rig_refinement.cc
  PUBLIC nir_geometry nir_sequence opencv_core opencv_aruco
  PRIVATE opencv_calib3d opencv_imgproc fmt::fmt Ceres::ceres)
nir_add_tests(nir_calibration_tests
  SOURCES axis_pivot_calibration_test.cc charuco_calibration_test.cc charuco_detection_test.cc pivot_calibration_test.cc
    pose_file_test.cc rig_refinement_test.cc spin_calibration_test.cc stereo_calibration_test.cc
    tool_learning_session_test.cc tool_learning_test.cc live_rig_refinement_test.cc
  LINKS nir_calibration nir_simulation nir_testing nir_tracking)
