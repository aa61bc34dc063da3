// Tool definitions (docs/interfaces.md "Tool definition", `nirtrack tools --check`): the bytes of one
// tool .json. An accepted tool must follow the documented rules and survive a save/load round trip;
// the symmetry check `tools --check` runs on it must not fail.
#include <nlohmann/json.hpp>

#include "Geometry/tool_definition.h"
#include "Geometry/tool_symmetry.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = nir::fuzz::ScratchDir() / "tool.json";
  nir::fuzz::WriteFile(path, data, size);
  nir::ToolDefinition tool;
  try {
    tool = nir::LoadToolDefinition(path.string());
  } catch (const nir::ToolFileError&) {
    return 0;
  }
  if (!nir::IsValidToolName(tool.name)) nir::fuzz::Broken("accepted tool name '" + tool.name + "'");
  if (tool.markers.size() < 3 || tool.markers.size() > 100) nir::fuzz::Broken("accepted marker count");
  if (tool.min_visible_markers < 3 || tool.min_visible_markers > static_cast<int>(tool.markers.size()))
    nir::fuzz::Broken("accepted min_visible_markers " + std::to_string(tool.min_visible_markers));
  try {
    nir::ParseToolDefinition(nir::ToolDefinitionToJson(tool), "round trip");
  } catch (const nir::ToolFileError& e) {
    nir::fuzz::Broken(std::string("an accepted tool does not parse after saving: ") + e.what());
  }
  if (tool.markers.size() <= 12) (void)nir::CheckToolSet({tool, nir::PaperTool('A')});
  return 0;
}
