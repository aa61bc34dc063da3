// Messages about sequence folders shared by the commands and frame sources that open them.
#pragma once

#include <string>

namespace nir {

// "SEQ: sequence has no frames (no image in left/ and right/; accepted: .png .tif ...)".
std::string NoFramesMessage(const std::string& folder);

}  // namespace nir
