// Patch refinement (paper section 4.3, with a stricter rule): cut away the
// paper no reader needs. A point of a patch is needed when, in some flat
// state, it is seen from above and lies inside that state's picture; all
// other paper is cut, whether it shows outside a picture (redundant paper the
// reader sees) or lies hidden under other paper. Visibility is exact: each
// patch's height just inside the motion is an affine function over the page
// (flat_state.h), so where another patch lies above it is a half-plane, and
// V-folds that change the order across an overlap are followed point by
// point. Since the top paper at every picture point is kept, the picture
// each state shows never loses paper.
//
// Some paper is kept whatever the pictures, only as far as the mechanism
// needs it:
//   - a strip along every hinge of the patch, `CraftLimits::min_strip_mm`
//     wide (no hinge is ever shortened);
//   - a strip around every slit, and slide patches whole (a slide patch is
//     never shorter than its slit needs);
//   - the glue between a piece and the patch it is glued onto: where either
//     of them keeps paper anyway, or their whole overlap when that leaves
//     too little to hold;
//   - the pull-tab.
// The ground is cropped too: it is printed and glued onto the page.
//
// What is left must be paper a person can cut: strips narrower than
// `min_strip_mm` are dropped, but a sliver a reader sees inside a picture is
// first widened into paper of its patch that lies inside both pictures
// (never redundant, whether seen or not) so that it can be cut out;
// notches narrower than `min_notch_mm` are filled, holes are filled, and a
// patch stays one piece (when the kept paper falls apart, each part is
// joined to the largest by the shortest strip a knife can cut). Booleans are CGAL's, exact; the
// morphology (min widths) is Clipper's offsetting.
//
// Each cut is checked on its own (hinges, slits, a simple outline) and the
// refined design as a whole again (kinematic invariants, collisions over the
// motion with the design's ground option). A cut that breaks a rule is
// undone for its patch alone, and the report says which patch and why.
#pragma once

#include <string>
#include <vector>

#include "popup/craft_limits.h"
#include "popup/design_file.h"
#include "popup/fidelity.h"
#include "popup/pattern.h"

namespace popup {

struct RefineOptions {
  CraftLimits craft;
  double min_piece_mm2 = 1.0;   // smaller leftovers are dropped
  double min_gain_mm2 = 1.0;    // a patch is only cut when it loses at least this
  double min_glue_mm2 = 40.0;   // a glued piece keeps at least this much of its overlap
};

// Refines `design` in place: sets design.outlines and the mechanism's
// polygons, design.refinement (the report, design_file.h) and returns it.
// The patterns must be placed as the design's (place_on_page).
RefinementReport refine(Design& design, const Pattern& source, const Pattern& target,
                        const RefineOptions& options = {});

}  // namespace popup
