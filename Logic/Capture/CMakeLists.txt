# The Aravis files compile to nothing without NIR_HAVE_ARAVIS.
nir_add_library(nir_capture
  SOURCES aravis_camera.cc aravis_stereo_source.cc capture_health.cc capture_options.cc frame_id_gap.cc
    sequence_source.cc timestamp_pairer.cc
  PUBLIC nir_sequence opencv_core nlohmann_json::nlohmann_json
  PRIVATE spdlog::spdlog)
if(NIR_WITH_ARAVIS)
  target_link_libraries(nir_capture PRIVATE PkgConfig::ARAVIS)
  target_compile_definitions(nir_capture PUBLIC NIR_HAVE_ARAVIS)
endif()
nir_add_tests(nir_capture_tests
  SOURCES aravis_stereo_source_test.cc frame_id_gap_test.cc sequence_source_test.cc timestamp_pairer_test.cc
  LINKS nir_capture $<$<BOOL:${NIR_WITH_ARAVIS}>:PkgConfig::ARAVIS>)
