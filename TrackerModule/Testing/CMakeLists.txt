if(Slicer_DIR)
  # A Slicer build: the application itself, with the module (Testing/App). The logic's MRML tests
  # run in the -DSlicerMRML_DIR build, beside SlicerOpenIGTLink's and SlicerIGT's logic.
  add_subdirectory(App)
else()
  add_subdirectory(Cxx)
  # SlicerIGT 81d44301 (2024), which skips pivot samples marked invalid, beside the Slicer 5.2 era
  # one that Cxx/ uses (-DNIR_SLICERIGT_2024_DIR=<build-igt.sh -p 2024's folder>).
  if(NIR_SLICERIGT_2024_DIR)
    add_subdirectory(SlicerIGT2024)
  endif()
endif()
