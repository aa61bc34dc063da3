nir_add_library(nir_sequence
  SOURCES sequence_folder.cc tracking_jsonl.cc
  PUBLIC nir_geometry opencv_core nlohmann_json::nlohmann_json
  PRIVATE opencv_imgcodecs)
nir_add_tests(nir_sequence_tests
  SOURCES sequence_folder_test.cc tracking_jsonl_test.cc
  LINKS nir_sequence opencv_imgcodecs)
