nir_add_library(nir_sequence
  SOURCES plus_sequence_file.cc sequence_folder.cc tracking_jsonl.cc
  PUBLIC nir_geometry opencv_core nlohmann_json::nlohmann_json
  PRIVATE opencv_imgcodecs)
nir_add_tests(nir_sequence_tests
  SOURCES plus_sequence_file_test.cc sequence_folder_test.cc tracking_jsonl_test.cc
  LINKS nir_sequence opencv_imgcodecs)
