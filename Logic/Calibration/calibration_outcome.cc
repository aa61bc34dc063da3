// Outcome names and SlicerIGT's messages (vtkSlicerPivotCalibrationLogic::GetErrorCodeAsString).
#include "Calibration/calibration_outcome.h"

namespace nir {

const char* ToString(CalibrationOutcome outcome) {
  switch (outcome) {
    case CalibrationOutcome::kSuccess: return "success";
    case CalibrationOutcome::kNotStarted: return "not_started";
    case CalibrationOutcome::kNotEnoughPoints: return "not_enough_points";
    case CalibrationOutcome::kNotEnoughVariation: return "not_enough_variation";
    case CalibrationOutcome::kHighError: return "high_error";
    case CalibrationOutcome::kInvalidInput: return "invalid_input";
    case CalibrationOutcome::kFailed: return "failed";
  }
  return "failed";
}

std::string OutcomeMessage(CalibrationOutcome outcome) {
  switch (outcome) {
    case CalibrationOutcome::kSuccess:
    case CalibrationOutcome::kNotStarted: return "";
    case CalibrationOutcome::kNotEnoughPoints: return "Couldn't perform calibration; not enough points";
    case CalibrationOutcome::kNotEnoughVariation:
      return "Couldn't perform calibration; not enough variation";
    case CalibrationOutcome::kHighError: return "Couldn't perform calibration; error is too high";
    case CalibrationOutcome::kInvalidInput:
      return "Couldn't perform calibration; invalid input pose";
    case CalibrationOutcome::kFailed: return "Couldn't perform calibration";
  }
  return "Couldn't perform calibration";
}

}  // namespace nir
