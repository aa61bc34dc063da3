nir_add_library(nir_geometry
  SOURCES atracsys_geometry.cc axis_pose.cc camera_model.cc ndi_rom.cc rigid_fit.cc stereo_rig.cc tool_definition.cc tool_symmetry.cc triangulation.cc
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE opencv_core)
nir_add_tests(nir_geometry_tests
  SOURCES atracsys_geometry_test.cc axis_pose_test.cc camera_model_test.cc ndi_rom_test.cc rigid_fit_test.cc stereo_rig_test.cc tool_definition_test.cc
    tool_symmetry_test.cc triangulation_test.cc
  LINKS nir_geometry opencv_core opencv_calib3d)
