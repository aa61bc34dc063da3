# Qt5 widgets shared by the Slicer module and any Qt front end: pivot calibration and tracker status.
# They depend on Tracking (LatestPoseBuffer) and Calibration only (docs/architecture.md).
set(CMAKE_AUTOMOC ON)
add_library(nir_widgets STATIC
  pivot_calibration_widget.h pivot_calibration_widget.cc
  tracker_status_widget.h tracker_status_widget.cc)
target_include_directories(nir_widgets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${NIR_SOURCE_DIR}/Logic)
target_link_libraries(nir_widgets PUBLIC nir_tracking nir_calibration Qt5::Widgets)

if(NIR_BUILD_TESTS)
  foreach(test_name pivot_calibration_widget_test tracker_status_widget_test)
    add_executable(nir_${test_name} ${test_name}.cc)
    target_link_libraries(nir_${test_name} PRIVATE nir_widgets Qt5::Test)
    add_test(NAME nir_${test_name} COMMAND nir_${test_name})
    set_tests_properties(nir_${test_name} PROPERTIES ENVIRONMENT QT_QPA_PLATFORM=offscreen
                         LABELS "unit;widgets" TIMEOUT 60)
  endforeach()
endif()
