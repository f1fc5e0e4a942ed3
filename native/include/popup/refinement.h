// Patch refinement (paper section 4.3, with a stricter rule, and growth):
// first each patch grows into the paper next to it that would lie inside
// both pictures (the source where it lies in the first state, the target
// where it lands in the second), then the paper no reader needs is cut.
//
// Growth: such paper is never redundant, and where it lies under paper
// that shows one picture only it lets that paper go. A patch grows only
// into paper no other piece of its body holds, never across one of its
// hinges, and not at all when it has a slit; a growth that breaks a rule
// (one of its hinges, or a collision over the motion) is tried again within
// the lines of the patch's hinges, then undone for that patch alone.
//
// The cut: a point of a patch is needed when it lies inside both pictures,
// or when, in some flat state, it is seen from above inside that state's
// picture and no paper inside both pictures lies under it (paper that shows
// one picture only is seen outside the other picture in the other state:
// where it can, the paper under it shows the picture instead). All other
// paper is cut, whether it shows outside a picture (redundant paper the
// reader sees) or lies hidden under other paper. Visibility is exact: each
// patch's height just inside the motion is an affine function over the page
// (flat_state.h), so where another patch lies above it is a half-plane, and
// V-folds that change the order across an overlap are followed point by
// point. Since the top paper at every picture point, or paper inside both
// pictures under it, is kept, the picture each state shows never loses paper.
//
// Some paper is kept whatever the pictures, only as far as the mechanism
// needs it:
//   - a strip `CraftLimits::min_strip_mm` wide along each hinge of the
//     patch, over the stretch where either of its two patches needs paper
//     next to it, at least `min_hinge_mm` long and whole when what is left
//     at an end would be shorter: the hinge is shortened to that stretch
//     (patch_outline.h). Where a cut still leaves paper of either patch
//     within half a notch of the hinge's line past it, the stretch grows
//     over that paper and every patch is cut again, so that no notch is
//     left between the two patches. A hinge of a slide or pull-tab patch
//     stays whole;
//   - a strip around every slit;
//   - on a slide patch, besides its hinge's strip, a spine twice
//     `min_strip_mm` wide from its hinge to its far edge, where it costs
//     least beyond the paper the slide shows, so that it stays through its
//     slit over the whole motion. A slide is never grown: its slit is cut
//     to its width;
//   - the glue between a piece and the patch it is glued onto: where either
//     of them keeps paper anyway, or their whole overlap when that leaves
//     too little to hold;
//   - the pull-tab.
// The ground is cropped too: it is printed and glued onto the page.
//
// What is left must be paper a person can cut: strips narrower than
// `min_strip_mm` are dropped (a sliver a reader sees inside a picture
// seldom is: the paper of its patch inside both pictures stays around it);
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
