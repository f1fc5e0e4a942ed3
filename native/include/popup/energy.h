// The paper's energy (section 4.2.1), exactly as published:
//   E  = ls Es + (1 - ls) Ef, ls = 0.4
//   Es = Ec + Ea
//   Ec = D(S1, U1) + D(S2, U2), the shape-context cost of each flat state's
//        outline against its pattern's outline (100 samples per contour)
//   Ea = sum over both states of la |S \ U| + (1 - la) |U \ S|, la = 0.1
//   Ef = area of the patch regions visible from the same side in both states
// with areas normalised by the total area of the patches. The pull-tab is
// not part of the picture and is left out of S and of the patch area.
// A colliding design scores above every collision-free one and an invalid
// one above both: collision adds kCollisionPenalty to E, invalid designs get
// kInvalidEnergy, and the solver ranks by those tiers before E (Ea has no
// upper bound when very little paper meets a large pattern).
//
// What the search ranks by (EnergyTerms::objective) is the published E, or,
// for the default preset, the same sum with Ea replaced by what a reader
// sees once refinement (refinement.h) has cut the paper no one needs:
//   Seen = ls ws sum_s (1 - IoU_s) + (1 - ls) F,
// IoU_s of the refined silhouette against the pattern, estimated on the
// rasters: a covered cell outside the pattern stays covered after
// refinement when some paper there is what the other state shows inside its
// pattern. Published Ea weighs redundancy at 0.1 and divides it by the total
// paper area, so stacked paper hides it; 1 - IoU counts it as a reader does.
// Seen has no shape-context term: it was two thirds of an evaluation's time
// and bought no IoU (nine bench pairs, seeds 1-6, three growths: mean IoU
// 0.867 with the refined outline's Ec, 0.865 without, the worse state of
// a design 0.816 against 0.819, at a third of the time), so the search
// spends that time on more growths (solver.h). Under Seen, Ec is not
// computed and E leaves it out; the solver reports the paper's E of its
// designs separately.
// F is the flip term as a reader meets it: Ef's paper (seen from the same
// side at the same point in both states) where it lies inside a picture in
// either state, over the pictures' mean area. There one state shows the
// other's print (painting.h); outside both, refinement cuts it. Divided by
// the paper's area, as Ef is, stacked paper dilutes it: on the nine bench
// pairs over seeds 1-6, a third of each picture showed the other's print
// under Ef and 0.14-0.15 under F (mean IoU 0.869 against 0.867, tenth
// percentile state 0.685 against 0.724). Counting all of Ef's paper, F
// cut the print as far but cost IoU (0.860) and made a one-PM design's
// last frame look more like its first: it paid for paper no one sees.
//
// The areas come from rasters of the flat states (flat_state.h) on one grid
// for both patterns, over the frame a design must stay in; the resolution is
// an option. A design that leaves the frame is invalid.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "popup/collision.h"
#include "popup/energy_terms.h"
#include "popup/flat_state.h"
#include "popup/mechanism.h"
#include "popup/pattern.h"
#include "popup/shape_context.h"

namespace popup {

constexpr double kCollisionPenalty = 1000.0;
constexpr double kInvalidEnergy = 1e6;

enum class Objective {
  Published,  // the paper's E
  Seen        // the refined silhouette's IoU deficit and F, the flip term a reader meets
};

struct EnergyOptions {
  double shape_weight = 0.4;      // ls
  double redundant_weight = 0.1;  // la
  Objective objective = Objective::Published;
  double seen_weight = 1.0;  // ws
  double raster_mm = 1.0;
  // Designs must stay, in both flat states, inside the frame: the two shapes'
  // bounding boxes grown by this fraction of their larger extent.
  double frame_margin = 0.05;
  ShapeContextOptions shape_context;  // 100 samples per contour
  CollisionOptions collision;  // ground_collision: the page is an obstacle
  // Skip the collision check (the caller checks it itself).
  bool check_collisions = true;
};

// The Seen sum from its terms: ls ws sum_s (1 - iou_s) + (1 - ls) flip.
double seen_objective(double flip, const double iou[2], const EnergyOptions& options);

// What the area and flip terms count on the two rasters: per state the
// pixels covered outside the pattern and the pattern's pixels left bare, and
// the pixels that show the same side of one patch in both states; for the
// Seen objective also the covered pixels outside the pattern that stay
// covered once refined.
struct AreaCounts {
  long redundant[2] = {0, 0};
  long unrepresented[2] = {0, 0};
  long same_side = 0;
  // Of those, the pixels inside a picture in either state: where one state
  // shows the other's print (or its page colour) on paper refinement keeps.
  long same_side_in_pictures = 0;
  long refined_redundant[2] = {0, 0};
};
AreaCounts area_counts(const Mechanism& mechanism, const FlatLayout layouts[2], const VisibilityRaster rasters[2],
                       const std::vector<unsigned char> masks[2]);
// The two patterns as the energy sees them: masks on the evaluation grid and
// outline descriptors, computed once per solve and shared by every
// evaluation (read-only, so safe across threads).
class EnergyModel {
 public:
  EnergyModel(const Pattern& source, const Pattern& target, const EnergyOptions& options = {});

  // The cheap terms come first (areas and flip from two rasters), then the
  // shape context, then collisions; evaluation stops as soon as the energy
  // is known to be at least `give_up_at`.
  EnergyTerms evaluate(const Mechanism& mechanism, double give_up_at = 1e300) const;

  // The stages of evaluate, for an evaluator that makes the rasters and
  // checks collisions elsewhere (gpu_evaluation.h).
  // The flat layouts (the tab left out) and the area of a raster cell as a
  // fraction of the picture's paper; false, with `terms` saying so, for an
  // invalid design.
  bool flat_layouts(const Mechanism& mechanism, FlatLayout layouts[2], double& cell_area, EnergyTerms& terms) const;
  // Ea and Ef from the pixel counts of the two rasters.
  void add_area_terms(const AreaCounts& counts, double cell_area, EnergyTerms& terms) const;
  // Ec from the two rasters (only what they cover matters): per state the
  // descriptor of the covered outline (none when it is too thin to describe,
  // which costs 1) matched against the pattern's. The second state is left
  // out when the first alone brings E to `give_up_at`.
  void add_shape_term(const VisibilityRaster rasters[2], EnergyTerms& terms, double give_up_at = 1e300) const;
  std::optional<ShapeDescriptor> describe_covered(const VisibilityRaster& raster) const;
  const ShapeDescriptor& pattern_descriptor(int state) const { return outlines_[state]; }
  void set_shape_term(double ec, EnergyTerms& terms) const;
  // True (and `terms` marked incomplete) when the objective has reached `give_up_at`.
  static bool give_up(EnergyTerms& terms, double give_up_at);
  const EnergyOptions& options() const { return options_; }
  // The frame and grid: [xmin, ymin, xmax, ymax] on the page.
  const Eigen::Vector4d& grid_bounds() const { return bounds_; }
  // Pattern masks on the grid (row-major, 1 inside), untransformed then transformed.
  const std::vector<unsigned char>& pattern_mask(int state) const { return masks_[state]; }
  int grid_width() const { return width_; }
  int grid_height() const { return height_; }
  // Inside pattern `state` (0 source, 1 target) at a page point, and the
  // distance from there to its boundary (mm, to the nearest grid cell).
  bool inside(int state, const Vec2& p) const;
  double boundary_distance(int state, const Vec2& p) const;

 private:
  EnergyOptions options_;
  Eigen::Vector4d bounds_;
  int width_ = 0, height_ = 0;
  std::vector<unsigned char> masks_[2];
  std::vector<float> boundary_distance_[2];
  long pattern_cells_[2] = {0, 0};
  int cell_at(const Vec2& p) const;
  void total(EnergyTerms& terms) const;  // E and the objective from the terms
  ShapeDescriptor outlines_[2];
};

// The outline of what a visibility raster covers (its largest component), in
// page millimetres, counter-clockwise; empty when nothing is covered.
Polygon2 covered_outline(const VisibilityRaster& raster);

}  // namespace popup
