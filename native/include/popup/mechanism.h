// A pop-up built from its linkage tree: patches, hinges and slits in the flat
// layout, the rigid bodies they form, and the kinematic steps that pose them.
// Building checks the validity of the parameters (degenerate patches, the VM
// angle equalities, the slide constraints, patches on one side of their
// hinge lines, gluing, working hinges at least CraftLimits::min_hinge_mm
// long) and throws popup::Error naming the node and the rule.
#pragma once

#include <vector>

#include "popup/craft_limits.h"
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

// One four-bar loop T1..T4 with hinges h1..h4, as laid out flat. For a PM
// the hinge lines are parallel; for a VM they are rays from the apex.
struct FourBar {
  NodeType type = NodeType::PM;
  int node = -1;           // -1: the pull-tab
  Line2 hinge_lines[4];    // h1..h4; for a VM the point is the apex
  int bodies[4] = {0, 0, 0, 0};  // body of T1..T4
  // VM: sector angles (radians, positive) and the follower branch.
  double alpha = 0.0;      // angle(h1, h4) = angle(h2, h3)
  double beta = 0.0;       // angle(h1, h2) = angle(h3, h4)
  int branch = 1;
  // Root only: the sign of the rotation of T2 about h1 that lifts it to +z.
  double lift_sign = 1.0;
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

// The input angle of the root, a smooth monotone function of t in [0, 1]
// from 0 to pi.
double drive_angle(double t);

// Canonical spherical four-bar: the follower angle phi for input theta of a
// VM with sector angles alpha = angle(h1,h4) and beta = angle(h1,h2), both
// positive, following the branch from phi(0) = 0 to phi(pi) = pi.
double vm_follower_angle(double alpha, double beta, double theta, int branch);
// The branch (+1 or -1) that leaves the flat state with phi > 0.
int vm_branch(double alpha, double beta);

}  // namespace popup
