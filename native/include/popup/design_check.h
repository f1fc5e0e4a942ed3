// The checks every design must pass, in one place: one degree of freedom
// (degrees_of_freedom.h), the kinematic invariants over its sampled motion
// (invariants.h) and no collision over the motion (collision.h), the page an
// obstacle when the design was made so. `popup-book check`, the Python
// binding and refinement (after each cut) all run this one.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "popup/collision.h"
#include "popup/degrees_of_freedom.h"
#include "popup/design_file.h"
#include "popup/invariants.h"
#include "popup/motion.h"

namespace popup {

struct DesignCheckOptions {
  // Unset: as the design says (MadeWith::ground_collision).
  std::optional<bool> ground_collision;
  MotionOptions motion;         // the samples the invariants are checked on
  CollisionOptions collision;   // its ground_collision is replaced as above
  InvariantTolerances tolerances;
};

struct DesignCheck {
  DegreesOfFreedom degrees_of_freedom;
  InvariantReport invariants;
  CollisionReport collisions;
  bool ground_collision = false;  // whether the page was an obstacle
  // Why the design fails, degrees of freedom first, then the invariants,
  // then each collision; empty when it passes.
  std::vector<std::string> failures;

  bool kinematics_ok() const { return degrees_of_freedom.value() == 1 && invariants.ok(); }
  bool ok() const { return failures.empty(); }
};

DesignCheck check_design(const Design& design, const DesignCheckOptions& options = {});

}  // namespace popup
