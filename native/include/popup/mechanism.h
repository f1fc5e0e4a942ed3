// A pop-up built from its linkage tree: patches, hinges and slits in the flat
// layout, the rigid bodies they form, and the kinematic steps that pose them
// (body_poses; sampled motions are motion.h).
// Building checks the validity of the parameters (degenerate patches, the VM
// angle equalities, the slide constraints, patches on one side of their
// hinge lines, gluing, working hinges at least CraftLimits::min_hinge_mm
// long) and throws popup::Error naming the node and the rule. An EP on the
// ground is the exception to the hinge lines: it lies on the page, and a
// body hinged to the ground turns about a line in the page, so it meets the
// page (and that paper) only in the two flat states, where it comes to rest
// on it; every other body is tested against it as usual (collision.h).
#pragma once

#include <vector>

#include "popup/craft_limits.h"
#include "popup/four_bar.h"
#include "popup/geometry.h"
#include "popup/linkage_tree.h"
#include "popup/patch.h"

namespace popup {

struct BuildOptions {
  double min_patch_area_mm2 = 1.0;
  double min_edge_mm = 0.5;
  double slit_margin_mm = 0.5;  // slits are this much longer at each end
  // A hinge that carries motion (every hinge but a child's first, which lies
  // on its parent's hinge between two glued patches) must be at least this
  // long: a shorter one cannot hold an axis in paper.
  double min_hinge_mm = CraftLimits{}.min_hinge_mm;
  // Samples of the motion used to check the slide and V-fold constraints.
  int constraint_samples = 181;
  // Off: only the flat layout (geometry rules), no motion-wide constraints;
  // for looking at a part of a tree while encoding it.
  bool check_motion = true;
};

// A slide patch hinged on one body and passing through a slit in another.
struct Slider {
  int node = -1;
  int bar = -1;            // the four-bar it belongs to
  int patch = -1;          // the slide patch
  int body = 0;            // its own body
  int hinge_body = 0;
  int slit_body = 0;
  Line2 hinge_line;        // direction along the hinge; point is its origin
  double hinge_start = 0.0, hinge_end = 0.0;  // positions along hinge_line
  double length = 0.0;     // from the hinge to the far edge
  Vec2 towards_slit = Vec2::UnitY();  // in-plane unit vector, hinge to slit, at t = 0
  Line2 slit_line;
};

struct Mechanism {
  std::vector<Patch> patches;
  std::vector<Hinge> hinges;
  std::vector<Slit> slits;
  int body_count = 1;
  // Kinematic steps in order: each four-bar's T1 and T2 bodies are posed by
  // earlier steps (the root's T1 is the ground).
  std::vector<FourBar> four_bars;
  std::vector<Slider> sliders;
  int root_bar = 0;
};

// Builds and validates. The pull-tab is added when tree.pull_tab.enabled.
Mechanism build_mechanism(const LinkageTree& tree, const BuildOptions& options = {});

// Total area (mm^2) of the patches that show the picture (is_picture).
double picture_area(const Mechanism& mechanism);

// Forward kinematics of the whole tree in one pass from the root, closed
// form at every step (four_bar.h; no iterative solving): the pose of every
// body at state t in [0, 1]; body 0 (the ground) is the identity.
std::vector<Pose> body_poses(const Mechanism& mechanism, double t);
// Pose of every patch at t (the pose of its body).
std::vector<Pose> patch_poses(const Mechanism& mechanism, double t);

}  // namespace popup
