// Outlines that replace the ones the linkage tree builds for some patches:
// refinement's crops (refinement.h) and an animator's hand edits. The tree
// still decides the kinematics, so a replacement must keep every hinge of
// its patch where it was (along its boundary, or inside it for the hinges
// that cross a patch: a slide patch's, the pull-tab's), every slit of its
// patch inside, and stay a simple counter-clockwise polygon; anything else is refused, naming the
// patch and what broke.
#pragma once

#include <map>
#include <string>

#include "popup/mechanism.h"

namespace popup {

// Patch id -> its replacement outline (flat layout, mm).
using Outlines = std::map<int, Polygon2>;

// Replaces the patches' polygons; throws popup::Error on the first outline
// that is not acceptable ("broken hinge", "slit outside", ...).
void apply_outlines(Mechanism& mechanism, const Outlines& outlines, double tolerance_mm = 1e-3);

}  // namespace popup
