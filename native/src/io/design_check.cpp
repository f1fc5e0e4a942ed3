#include "popup/design_check.h"

namespace popup {

DesignCheck check_design(const Design& design, const DesignCheckOptions& options) {
  const Mechanism& m = design.mechanism;
  DesignCheck check;
  check.degrees_of_freedom = degrees_of_freedom(m);
  check.invariants = check_invariants(m, sample_motion(m, options.motion), options.tolerances);
  CollisionOptions collision = options.collision;
  collision.ground_collision = options.ground_collision.value_or(design.options.ground_collision);
  check.ground_collision = collision.ground_collision;
  check.collisions = find_collisions(m, collision);

  const DegreesOfFreedom& dof = check.degrees_of_freedom;
  if (dof.value() != 1)
    check.failures.push_back("the pop-up has " + std::to_string(dof.value()) + " degrees of freedom, not 1 (" +
                             std::to_string(dof.moving_bodies) + " moving bodies, " + std::to_string(dof.joints) +
                             " joints)");
  for (const std::string& f : check.invariants.failures) check.failures.push_back("the kinematic invariants fail: " + f);
  if (!check.collisions.collision_free)
    for (const std::string& c : check.collisions.messages(m)) check.failures.push_back(c);
  return check;
}

}  // namespace popup
