// Outcome codes of pivot and spin calibration, with the messages SlicerIGT shows for them
// (SlicerIGT PivotCalibration/Logic/vtkSlicerPivotCalibrationLogic.cxx GetErrorCodeAsString, after
// IGSIO IGSIOCalibration/vtkIGSIOAbstractStylusCalibrationAlgo.h CalibrationErrorCode).
#pragma once

#include <stdexcept>
#include <string>

namespace nir {

enum class CalibrationOutcome {
  kSuccess,
  kNotStarted,          // nothing collected yet
  kNotEnoughPoints,     // fewer poses (or, after outlier removal, inliers) than the minimum
  kNotEnoughVariation,  // orientation spread below the minimum, or rotation about one axis only
  kHighError,           // the calibration error exceeds the accepted maximum
  kInvalidInput,        // a pose is not finite or not a rotation
  kFailed,              // the solver found no solution (rank deficient, not finite)
};

// "success", "not_started", "not_enough_points", "not_enough_variation", "high_error",
// "invalid_input", "failed": stable names for JSON and scripts.
const char* ToString(CalibrationOutcome outcome);
// SlicerIGT's wording ("Couldn't perform calibration; not enough variation"); empty for kSuccess and
// kNotStarted, as there.
std::string OutcomeMessage(CalibrationOutcome outcome);

// Input a pivot or spin calibration cannot use: the outcome code and a message saying why (counts,
// degrees, millimetres).
class PivotCalibrationError : public std::runtime_error {
 public:
  explicit PivotCalibrationError(const std::string& what,
                                 CalibrationOutcome outcome = CalibrationOutcome::kFailed)
      : std::runtime_error(what), outcome_(outcome) {}
  PivotCalibrationError(CalibrationOutcome outcome, const std::string& what)
      : PivotCalibrationError(what, outcome) {}
  CalibrationOutcome outcome() const { return outcome_; }

 private:
  CalibrationOutcome outcome_;
};

}  // namespace nir
