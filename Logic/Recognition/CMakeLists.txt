# The default recognizer is five files: default_recognizer.cc (construction and the frame's steps),
# tool_hypotheses.cc, negative_evidence.cc, global_interpretation.cc and guided_recognition.cc
# (default_recognizer_impl.h); tracking_mode.cc keeps the tracked tools between frames.
nir_add_library(nir_recognition
  SOURCES default_recognizer.cc global_interpretation.cc guided_recognition.cc negative_evidence.cc
    paper_recognizer.cc recognizer.cc stereo_candidates.cc tool_hypotheses.cc tracking_mode.cc
  PUBLIC nir_detection nir_geometry)
nir_add_tests(nir_recognition_tests
  SOURCES default_recognizer_test.cc global_interpretation_test.cc paper_recognizer_test.cc
    stereo_candidates_test.cc tool_hypotheses_test.cc tracking_mode_test.cc
  LINKS nir_recognition nir_testing)
