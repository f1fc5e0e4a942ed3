// The closed forms of one four-bar loop T1..T4 (hinges h1..h4), the step
// from which the whole tree is posed: the root's drive angle, a V-fold's
// follower angle and branch (a spherical four-bar), and the loop closed for
// a given input. A PM's hinge lines are parallel; a VM's are rays from its
// apex.
#pragma once

#include "popup/geometry.h"
#include "popup/linkage_tree.h"

namespace popup {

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

// The input angle of the root, a smooth monotone function of t in [0, 1]
// from 0 to pi.
double drive_angle(double t);

// Canonical spherical four-bar: the follower angle phi for input theta of a
// VM with sector angles alpha = angle(h1,h4) and beta = angle(h1,h2), both
// positive, following the branch from phi(0) = 0 to phi(pi) = pi.
double vm_follower_angle(double alpha, double beta, double theta, int branch);
// The branch (+1 or -1) that leaves the flat state with phi > 0.
int vm_branch(double alpha, double beta);

struct FourBarPoses {
  Pose coupler;   // T3 relative to T1
  Pose follower;  // T4 relative to T1
};
// Closes the loop: given T2 relative to T1 (a rotation about h1), the poses of
// T3 and T4 relative to T1.
FourBarPoses solve_four_bar(const FourBar& bar, const Pose& input_relative);

}  // namespace popup
