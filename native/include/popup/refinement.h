// Patch refinement (paper section 4.3): cut away the paper that shows
// outside both pictures. A point of a patch is redundant when, in each flat
// state, it lies outside that state's picture; what one state needs is
// never cut for the other's sake. Some paper is kept whatever the pictures:
//   - a strip along every hinge of the patch (so no hinge is ever lost, not
//     even in part),
//   - a strip around every slit, and slide patches whole (a slide patch is
//     never shorter than its slit needs),
//   - the glue: where the patch is glued onto another, and where others are
//     glued onto it,
//   - the ground (it is the page) and the pull-tab.
// A patch must stay one piece: when the kept paper falls apart, the patch
// keeps the convex hull of it instead (the patches the tree builds are
// convex quadrilaterals, so that is one piece too), and holes are filled
// (no windows cut inside a patch). The booleans are CGAL's, exact.
//
// The refined design is checked again (kinematic invariants and collisions
// over the motion, with the design's ground-collision option); if it failed,
// refinement is undone and the report says why.
#pragma once

#include <string>
#include <vector>

#include "popup/design_file.h"
#include "popup/pattern.h"

namespace popup {

struct RefineOptions {
  double hinge_strip_mm = 3.0;  // paper kept on each side of a hinge
  double slit_strip_mm = 3.0;   // paper kept around a slit
  double min_piece_mm2 = 1.0;   // smaller leftovers are dropped
  double min_gain_mm2 = 1.0;    // a patch is only cut when it loses at least this
};

// Areas in mm^2 of the picture patches (the tab left out), per flat state
// (0 untransformed, 1 transformed): paper outside the picture (redundant)
// and picture no paper covers (unrepresented); exact, from CGAL's booleans.
struct CoverageAreas {
  double redundant[2] = {0.0, 0.0};
  double unrepresented[2] = {0.0, 0.0};
  double paper = 0.0;  // total area of the picture patches
};

struct RefinementReport {
  CoverageAreas before, after;
  std::vector<int> cropped_patches;
  double removed_mm2 = 0.0;
  bool undone = false;     // the refined design failed its checks
  std::string undone_why;  // which check, when undone
};

CoverageAreas coverage_areas(const Mechanism& mechanism, const Pattern& source, const Pattern& target);

// Refines `design` in place: sets design.outlines and the mechanism's
// polygons, design.refinement (the report as JSON) and returns the report.
// The patterns must be placed as the design's (place_on_page).
RefinementReport refine(Design& design, const Pattern& source, const Pattern& target,
                        const RefineOptions& options = {});

nlohmann::json to_json(const RefinementReport& report);

}  // namespace popup
