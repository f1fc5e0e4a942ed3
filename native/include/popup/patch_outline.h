// Outlines that replace the ones the linkage tree builds for some patches:
// refinement's crops (refinement.h) and an animator's hand edits. The tree
// still decides the kinematics, so a replacement must keep every hinge of
// its patch on its line, every slit of its patch inside, and stay a simple
// counter-clockwise polygon; anything else is refused, naming the patch and
// what broke.
//
// A hinge along the edges of its two patches may be shortened: it is then
// the one stretch of its line along which both outlines still run, at least
// `min_hinge_mm` long (or all of it, when the tree built it shorter). A
// hinge that crosses a patch (a slide patch's, the pull-tab's) is kept whole:
// its ends stay inside the outline.
#pragma once

#include <map>
#include <string>

#include "popup/craft_limits.h"
#include "popup/mechanism.h"

namespace popup {

// How far an outline may stray from a hinge's line and still run along it,
// or from a hinge's or slit's end and still hold it: 10 um, far under a
// printer's dot (42 um at 600 dpi). Cutting leaves vertices a few um off
// where Clipper rounds an arc next to a hinge.
constexpr double kOutlineToleranceMm = 1e-2;

// Patch id -> its replacement outline (flat layout, mm).
using Outlines = std::map<int, Polygon2>;

// Replaces the patches' polygons and shortens their hinges to what the
// outlines keep; throws popup::Error on the first outline that is not
// acceptable ("broken hinge", "slit outside", ...), leaving `mechanism` as
// it was.
void apply_outlines(Mechanism& mechanism, const Outlines& outlines, double min_hinge_mm = CraftLimits{}.min_hinge_mm,
                    double tolerance_mm = kOutlineToleranceMm);

}  // namespace popup
