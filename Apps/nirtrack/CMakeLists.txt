# nirtrack: a thin command-line shell over Logic/, one file per subcommand (command_*.cc). Each file
# registers itself with the CommandRegistry, so adding a subcommand touches no other file.
file(GLOB NIRTRACK_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/command_*.cc)
add_executable(nirtrack main.cc command_registry.cc ${NIRTRACK_COMMANDS})
target_include_directories(nirtrack PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(nirtrack PRIVATE CLI11::CLI11 spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json)
# Libraries that exist are linked; each stage adds itself to NIR_APP_LIBRARIES in its CMakeLists.
get_property(nir_app_libraries GLOBAL PROPERTY NIR_APP_LIBRARIES)
target_link_libraries(nirtrack PRIVATE ${nir_app_libraries})
install(TARGETS nirtrack RUNTIME DESTINATION bin)
