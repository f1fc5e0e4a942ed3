// The Kutzbach-Gruebler count of the paper's appendix, M = 3 (n - j) + sum f,
// over the rigid bodies and joints of a built pop-up: n moving bodies (glued
// pieces are one body; the ground does not move), j joints: each hinge
// between two bodies (hinges on one line between the same two bodies are one
// joint, f = 1) and each slit (the slide patch turns and slides in it, f = 2).
#pragma once

#include "popup/mechanism.h"

namespace popup {

struct DegreesOfFreedom {
  int moving_bodies = 0;
  int joints = 0;
  int joint_freedoms = 0;
  int value() const { return 3 * (moving_bodies - joints) + joint_freedoms; }
};

DegreesOfFreedom degrees_of_freedom(const Mechanism& mechanism);

}  // namespace popup
