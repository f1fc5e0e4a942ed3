// The hard constraint: over the motion no two patches pass through each
// other, except where the design lets them: patches of one rigid body (glued
// together), patches of two bodies joined by a hinge (their planes meet only
// on the hinge line), and a slide patch and the patch its slit is cut in
// (their planes meet only on the slit line, and the slit is cut as long as
// the crossing needs). Optionally the page is an obstacle: nothing may go
// below it.
//
// Time sampling. States are refined (motion.h, adaptive_samples) until no
// patch vertex moves more than max_step_mm between neighbouring samples. A
// patch moves rigidly, so no point of it moves farther than its vertices do,
// and between samples each point stays within max_step_mm of where it was at
// a sample (a body turns by well under a degree per step, so its path
// between samples bulges from the straight chord by a negligible fraction
// of that). A crossing that both neighbouring samples miss therefore reaches
// less than max_step_mm into the other patch at every moment in between:
// with the default 0.1 mm, thinner than the paper. Near the flat states the
// layers are separated by far more than rounding, since the first samples
// are already a finite step away from t = 0 and t = 1; the flat states
// themselves (everything coplanar, stacked) are contacts, not crossings, and
// are not tested.
//
// Culling: axis-aligned boxes per patch and per triangle at each sample (a
// pop-up has tens of patches, so boxes are as good as OBB trees here).
#pragma once

#include <string>
#include <vector>

#include "popup/mechanism.h"

namespace popup {

struct CollisionOptions {
  bool ground_collision = false;
  double max_step_mm = 0.1;
  // Penetration shallower than this is a touch (shared points, edges resting
  // on each other), not a crossing.
  double tolerance_mm = 1e-4;
  int min_samples = 64;
  int max_samples = 200000;
  // When max_samples cuts the refinement short, the argument above does
  // not hold: count the design as not collision-free (off for quick looks).
  bool require_step_bound = true;
};

struct Collision {
  int patches[2] = {-1, -1};  // second is -1 for the page
  double first_t = 0.0;
  double last_t = 0.0;
};

struct CollisionReport {
  bool collision_free = true;
  std::vector<Collision> collisions;  // one per pair, in order of first_t
  int samples = 0;
  double largest_step_mm = 0.0;  // the largest vertex step between samples
  bool step_bound_met = true;
  // One line per colliding pair ("patch 3 (T4 of node 0) passes through the
  // page for t in [0.2, 0.4]"), and why collisions are not ruled out when
  // the sampling fell short.
  std::vector<std::string> messages(const Mechanism& mechanism) const;
  std::string describe(const Mechanism& mechanism) const;  // the messages, a line each
};

CollisionReport find_collisions(const Mechanism& mechanism, const CollisionOptions& options = {});

// True when the pair of bodies may touch by design: one body, or two joined
// by a hinge.
std::vector<std::vector<bool>> exempt_body_pairs(const Mechanism& mechanism);
// True for a slide patch and the patch its slit is cut in (only that patch:
// paper glued onto it is not cut).
bool slit_pair(const Mechanism& mechanism, int patch_a, int patch_b);

}  // namespace popup
