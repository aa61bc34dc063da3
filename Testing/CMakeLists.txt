# Integration tests: the nirtrack program driven by real peers (pyigtl, raw sockets) and real files.
# Each pytest file is one CTest test; the program is passed in NIRTRACK, a scratch folder in NIR_TEST_TMP.
set(NIR_PYTHON ${NIR_SOURCE_DIR}/.venv/bin/python)

function(nir_add_pytest name file)
  if(NOT EXISTS ${NIR_PYTHON})
    message(WARNING "${NIR_PYTHON} missing (run scripts/install-deps.sh): ${name} is not registered")
    return()
  endif()
  add_test(NAME ${name}
    COMMAND ${NIR_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/Python/${file})
  set_tests_properties(${name} PROPERTIES
    LABELS integration
    ENVIRONMENT "NIRTRACK=$<TARGET_FILE:nirtrack>;NIR_TEST_TMP=${CMAKE_BINARY_DIR}/test-tmp/${name};NIR_RESOURCES=${NIR_RESOURCES_DIR}"
    TIMEOUT 600)
endfunction()

# The two longest (mostly waiting on servers and cameras) first: CTest starts tests in this order
# when it has no timings yet, and they should not run alone at the end.
nir_add_pytest(python_faults test_faults.py)
nir_add_pytest(python_camera_supervision test_camera_supervision.py)
nir_add_pytest(python_cli_tools test_cli_tools.py)
nir_add_pytest(python_capture_commands test_capture_commands.py)
nir_add_pytest(python_serve_protocol test_serve_protocol.py)
nir_add_pytest(python_serve_track test_serve_track.py)
nir_add_pytest(python_serve_load test_serve_load.py)
nir_add_pytest(python_serve_plus test_serve_plus.py)
nir_add_pytest(python_serve_recording test_serve_recording.py)
nir_add_pytest(python_rig_health test_rig_health.py)
nir_add_pytest(python_rig_refinement test_rig_refinement.py)
nir_add_pytest(python_simulate test_simulate.py)
nir_add_pytest(python_track test_track.py)
nir_add_pytest(python_view_snapshot test_view_snapshot.py)
nir_add_pytest(python_detect test_detect.py)
nir_add_pytest(python_calibration test_calibration_cli.py)
nir_add_pytest(python_bench test_bench.py)
nir_add_pytest(python_charuco test_charuco_cli.py)
nir_add_pytest(python_pivot_sksurgery test_pivot_sksurgery.py)
nir_add_pytest(python_plus_formats test_plus_formats.py)
