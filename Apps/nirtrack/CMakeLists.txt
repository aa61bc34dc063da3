# nirtrack: a thin command-line shell over Logic/, one file per subcommand (command_*.cc). Each file
# registers itself with the CommandRegistry, so adding a subcommand touches no other file.
file(GLOB NIRTRACK_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/command_*.cc)
add_executable(nirtrack main.cc command_registry.cc serve_refinement.cc ${NIRTRACK_COMMANDS})
target_include_directories(nirtrack PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(nirtrack PRIVATE CLI11::CLI11 spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json)
# nir_testing only for `nirtrack bench` (detection, recognition and streaming timing).
target_link_libraries(nirtrack PRIVATE nir_session nir_evaluation nir_testing nir_streaming nir_tracking
  nir_calibration nir_simulation nir_reconstruction nir_recognition nir_detection nir_capture
  nir_sequence nir_geometry opencv_core opencv_imgcodecs)
install(TARGETS nirtrack RUNTIME DESTINATION bin)
# nirtrack view (command_view.cc): the VTK 3D view, when VTK was found at top level. Only the modules
# it uses are linked. Debian's VTK::InteractionStyle pulls in VTK::mpi, whose MPI::MPI_C the
# top-level CMakeLists.txt finds beside VTK (in Slicer's build, find_package(Slicer) already has).
if(VTK_FOUND)
  set(nir_view_vtk_modules VTK::CommonCore VTK::FiltersSources VTK::IOImage VTK::RenderingCore
    VTK::RenderingFreeType VTK::RenderingOpenGL2)
  if(TARGET MPI::MPI_C)
    list(APPEND nir_view_vtk_modules VTK::InteractionStyle)
  endif()
  target_link_libraries(nirtrack PRIVATE ${nir_view_vtk_modules})
  target_compile_definitions(nirtrack PRIVATE NIR_HAVE_VTK)
  vtk_module_autoinit(TARGETS nirtrack MODULES ${nir_view_vtk_modules})
endif()
