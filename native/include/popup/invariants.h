// The kinematic facts every design must keep over its motion: patches stay
// rigid, every hinge stays shared, both end states are flat, every hinge of
// a PM or VM turns by exactly pi, V-fold angle equalities and slide lines
// lie as the paper requires. Checked on a sampled motion.
#pragma once

#include <string>
#include <vector>

#include "popup/mechanism.h"
#include "popup/motion.h"

namespace popup {

struct InvariantReport {
  double max_rigidity_error = 0.0;   // |R^T R - I| over poses
  double max_hinge_gap_mm = 0.0;     // hinge endpoints as carried by either patch
  double max_flatness_mm = 0.0;      // |z| of any vertex at t = 0 and t = 1
  double max_hinge_turn_error = 0.0; // radians, | |turn| - pi | over PM and VM hinges
  double max_vm_angle_error = 0.0;   // radians, angle equalities
  double max_slide_line_error = 0.0; // slide hinge and slit against their mechanism
  std::vector<std::string> failures;
  bool ok() const { return failures.empty(); }
};

struct InvariantTolerances {
  double rigidity = 1e-9;
  double hinge_gap_mm = 1e-6;
  double flatness_mm = 1e-6;
  double hinge_turn = 1e-6;
  double angle = 1e-9;
  double slide_line = 1e-9;
};

InvariantReport check_invariants(const Mechanism& mechanism, const Motion& motion,
                                 const InvariantTolerances& tolerances = {});

// The turn of hinge `hinge` from t = 0 to t: the signed angle of one patch
// relative to the other about the hinge line.
double hinge_turn(const std::vector<Pose>& patch_poses, const Hinge& hinge);

}  // namespace popup
