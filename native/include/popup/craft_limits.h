// What a person with a craft knife, a bone folder and glue can make: the
// smallest features a design, its refinement and its blueprint may ask for.
// One set of numbers for the search, refinement and the blueprint, so that
// what one stage allows the next can build.
#pragma once

namespace popup {

struct CraftLimits {
  // A working hinge (a crease that carries motion) shorter than this cannot
  // hold an axis: it is refused rather than taped.
  double min_hinge_mm = 8.0;
  // The narrowest strip of paper a knife cuts cleanly and that stays flat.
  double min_strip_mm = 4.0;
  // Holes (windows inside a piece) smaller than this are not cut.
  double min_hole_mm2 = 10.0;
  // A notch (a gap between two parts of one outline) narrower than this is
  // filled: the knife cannot turn inside it.
  double min_notch_mm = 4.0;
  // A glue tab this deep holds; shallower is taped.
  double min_tab_depth_mm = 6.0;
  // Printed text no smaller than this (cap height) stays readable.
  double min_text_mm = 2.0;
};

}  // namespace popup
