// What a reader sees: each flat state from above, the union of the posed
// picture paper (the pull-tab's pieces left out) against the picture's shape
// on the page, from exact polygons (CGAL's booleans). Stacking does not
// matter here: whatever paper lies anywhere in the stack is seen from above.
//
// Per state s, with U the seen paper and S the picture:
//   iou                 |U n S| / |U u S|
//   redundant_share     |U \ S| / |U|   (seen paper that is not the picture)
//   unrepresented_share |S \ U| / |S|   (picture no paper shows)
// This is the measure the default search ranks its designs by after
// refinement; the published energy (energy.h) is the paper's means to it.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "popup/mechanism.h"

namespace popup {

struct Pattern;  // pattern.h

// Areas in mm^2, per flat state (0 untransformed, 1 transformed).
struct CoverageAreas {
  double seen[2] = {0.0, 0.0};           // |U|
  double picture[2] = {0.0, 0.0};        // |S|
  double redundant[2] = {0.0, 0.0};      // |U \ S|
  double unrepresented[2] = {0.0, 0.0};  // |S \ U|
  double paper = 0.0;                    // total area of the picture patches
};

// The patterns must be placed as the mechanism's (place_on_page).
CoverageAreas coverage_areas(const Mechanism& mechanism, const Pattern& source, const Pattern& target);

struct Fidelity {
  double iou[2] = {0.0, 0.0};
  double redundant_share[2] = {0.0, 0.0};
  double unrepresented_share[2] = {0.0, 0.0};

  double mean_iou() const { return 0.5 * (iou[0] + iou[1]); }
  double min_iou() const { return iou[0] < iou[1] ? iou[0] : iou[1]; }
};

Fidelity fidelity(const CoverageAreas& areas);
Fidelity fidelity(const Mechanism& mechanism, const Pattern& source, const Pattern& target);

// {"iou": [s0, s1], "redundant_share": [s0, s1], "unrepresented_share": [s0, s1]}
nlohmann::json to_json(const Fidelity& fidelity);
// Throws popup::Error naming `where` and the member at fault.
Fidelity fidelity_from_json(const nlohmann::json& json, const std::string& where);

}  // namespace popup
