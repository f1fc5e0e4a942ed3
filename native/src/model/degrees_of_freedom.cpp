#include "popup/degrees_of_freedom.h"

#include <set>
#include <utility>

namespace popup {

DegreesOfFreedom degrees_of_freedom(const Mechanism& m) {
  DegreesOfFreedom dof;
  dof.moving_bodies = m.body_count - 1;
  std::set<std::pair<int, int>> hinged;
  for (const Hinge& h : m.hinges) {
    int a = m.patches[h.patches[0]].body, b = m.patches[h.patches[1]].body;
    if (a == b) continue;
    if (a > b) std::swap(a, b);
    hinged.insert({a, b});
  }
  dof.joints = static_cast<int>(hinged.size() + m.slits.size());
  dof.joint_freedoms = static_cast<int>(hinged.size() + 2 * m.slits.size());
  return dof;
}

}  // namespace popup
