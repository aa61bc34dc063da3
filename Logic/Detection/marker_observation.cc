// Names of the rejection reasons, as written to JSON and drawn on overlays.
#include "Detection/marker_observation.h"

namespace nir {

const char* ToString(RejectReason reason) {
  switch (reason) {
    case RejectReason::kTooSmall: return "too_small";
    case RejectReason::kTooLarge: return "too_large";
    case RejectReason::kNotRound: return "not_round";
    case RejectReason::kTouchesBorder: return "touches_border";
    case RejectReason::kMerged: return "merged";
    case RejectReason::kNotInLensDomain: return "not_in_lens_domain";
    case RejectReason::kOther: return "other";
  }
  return "other";
}

}  // namespace nir
