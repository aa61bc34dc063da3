nir_add_stage(nir_geometry DEPS Eigen3::Eigen nlohmann_json::nlohmann_json ${OpenCV_LIBS})
target_include_directories(nir_geometry PUBLIC ${OpenCV_INCLUDE_DIRS})
