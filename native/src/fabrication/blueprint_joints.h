// How the blueprint's pieces are joined (blueprint.h tells the rules): a
// glue tab for each hinge, a glued area or a flat tab for each glued patch,
// through a slit for an opposite linkage, and the slits the slide patches
// pass through; hinges with no room for a tab are taped. Private to
// native/src/fabrication/blueprint*.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "popup/blueprint.h"

namespace popup::blueprint_detail {

// How one piece is joined to another.
struct Joint {
  enum Kind { HingeTab, GlueArea, FlatTab, SlitTab } kind = HingeTab;
  int hinge = -1;
  int carrier = -1;      // the patch with the tab (GlueArea: the glued patch)
  int destination = -1;  // the patch it is glued onto
  Segment base;          // flat layout: the tab's base on the carrier
  Polygon2 tab;          // flat layout, the carrier's frame: the tab as printed, base first
  int tab_half = 1;      // the carrier half it hangs on: +1 front, -1 reverse
  Polygon2 mark;         // flat layout: where it is glued on the destination
  Affine2 mark_to_tab;   // the mark onto the tab as printed (a reflection when it folds over)
  int mark_face = 1;
  int carrier_face = 1;  // GlueArea: the carrier's face glued over the same area
  Segment slit;          // SlitTab: on the destination
  double slit_needed = 0.0;  // SlitTab: the tab's width where it passes
  std::string label;
};

// Poses that show which way each patch turns as the mechanism opens: the
// design's sampled motion, or a few states when it has none.
std::vector<std::vector<Pose>> opening_poses(const Design& design);

// The joints of a design under one numbering of its patches.
struct BlueprintJoints {
  const Design& design;
  const BlueprintOptions& options;
  const Mechanism& m;
  std::vector<std::vector<Pose>> poses;
  std::vector<Joint> joints;
  std::vector<int> taped;    // hinges too short for a tab
  std::vector<std::pair<int, int>> butted;  // glued patches with no room for a tab, and their hosts
  std::vector<int> part_of;  // patch -> part number
  double tab_angle;
  // Every slit cut in each patch (flat layout): the slide patches' and those
  // the flat tabs of opposite linkages pass through. No glue may close them.
  std::vector<std::vector<Segment>> slits_on;
  double glue_clearance;     // glue keeps this far from a slit

  BlueprintJoints(const Design& d, const BlueprintOptions& o);

  // Numbers the patches in `order` (part 1 first) and makes every joint
  // afresh: which piece carries a hinge's tab follows the part numbers.
  void number(const std::vector<int>& order);

  std::string patch_name(int id) const;  // patch.h's name: "T2 of node 0", "ground", "pull-tab T3"
  std::string piece_name(int id) const;  // "piece 4 (EP 5)"

  // The design's slit, lengthened to the slide patch's width plus clearance
  // where the patch holding it has room; `width` is the slide patch's.
  Segment slide_slit(const Slit& s, double& width) const;

 private:
  void make_joints();
  bool hinged(int a, int b) const;
  // A tab on `carrier` along the hinge segment, glued onto `destination`;
  // empty when the carrier does not end at the hinge or nothing fits.
  Joint hinge_tab(const Hinge& h, int carrier, int destination) const;
  void add_hinge_joints();
  // The glued patches that only extend their host across a hinge line: a
  // flat tab over the edge they share, through a slit for an opposite linkage.
  void add_flat_tab_joints();
  // Where a glued patch overlaps its host enough to be glued flat there: the
  // largest piece of their overlap (the host may be non-convex once refined).
  std::optional<Polygon2> glue_overlap(const Patch& p) const;
  // Glued flat where they overlap, the glue cut back from every slit in
  // either patch so that none is closed.
  void add_glue_area_joints();
};

}  // namespace popup::blueprint_detail
