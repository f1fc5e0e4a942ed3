#include "popup/patch.h"

#include "popup/error.h"

namespace popup {

const char* to_string(PatchRole role) {
  switch (role) {
    case PatchRole::Ground: return "ground";
    case PatchRole::Tab: return "tab";
    case PatchRole::Mechanism: return "mechanism";
    case PatchRole::Extended: return "extended";
    case PatchRole::Slide: return "slide";
  }
  return "?";
}

PatchRole patch_role_from_string(const std::string& name) {
  for (PatchRole r : {PatchRole::Ground, PatchRole::Tab, PatchRole::Mechanism, PatchRole::Extended, PatchRole::Slide})
    if (name == to_string(r)) return r;
  throw Error("unknown patch role '" + name + "' (expected ground, tab, mechanism, extended or slide)");
}

std::string patch_name(const Patch& patch) {
  const std::string node = std::to_string(patch.node);
  switch (patch.role) {
    case PatchRole::Ground: return "ground";
    case PatchRole::Tab: return "pull-tab T" + std::to_string(patch.index);
    case PatchRole::Mechanism: break;
    case PatchRole::Extended: return "extended patch of node " + node;
    case PatchRole::Slide: return "slide patch of node " + node;
  }
  return "T" + std::to_string(patch.index) + " of node " + node;
}

std::string describe_patch(const Patch& patch) {
  return "patch " + std::to_string(patch.id) + " (" + patch_name(patch) + ")";
}

}  // namespace popup
