// The pivot test of ../Cxx, compiled here against SlicerIGT 81d44301's Pivot Calibration (see
// CMakeLists.txt); NIR_SLICERIGT_2024 is defined for it.
#include "../Cxx/vtkSlicerNIRTrackerPivotCalibrationTest.cxx"
