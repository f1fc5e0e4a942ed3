// Shared helpers for the native tests: the shipped example designs.
#pragma once

#include <string>
#include <vector>

#include "popup/design_file.h"
#include "popup/error.h"

namespace popup::testing {

inline std::string example_path(const std::string& name) {
  return std::string(POPUP_SOURCE_DIR) + "/blend_samples/designs/" + name + ".json";
}
inline std::string fixture_path(const std::string& name) {
  return std::string(POPUP_SOURCE_DIR) + "/tests/fixtures/designs/" + name + ".json";
}
inline Design example(const std::string& name) { return read_design(example_path(name)); }

// Every hand-built example: each kind of node and linkage.
inline const std::vector<std::string>& example_names() {
  static const std::vector<std::string> names{
      "pm_root",          "vm_root",          "pm_on_pm_inner",        "pm_on_pm_supplemental",
      "pm_on_pm_opposite", "vm_on_pm_inner",  "vm_on_pm_supplemental", "vm_on_pm_opposite",
      "pm_on_vm_inner",   "pm_on_vm_supplemental", "pm_on_vm_opposite", "sm_on_pm",
      "sm_on_vm",         "ep_on_pm",         "ep_on_vm",              "five_mechanisms",
      "figure9"};
  return names;
}

// The message of the popup::Error that `statement` throws ("" when none).
template <typename F>
std::string error_message(F statement) {
  try {
    statement();
  } catch (const Error& error) {
    return error.what();
  }
  return "";
}

// The patch of a node by its index T1..T4 (0 for EP and slide patches).
inline const Patch& patch_of(const Mechanism& m, int node, int index) {
  for (const Patch& p : m.patches)
    if (p.node == node && p.index == index) return p;
  throw Error("no such patch");
}

}  // namespace popup::testing
