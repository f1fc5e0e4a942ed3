// What a collision check tests, shared by the CPU's (collision.cpp) and the
// GPU's (native/cuda/gpu_evaluation.cpp), so that the two test the same
// pairs on the same samples of the motion.
#pragma once

#include <utility>
#include <vector>

#include "popup/collision.h"
#include "popup/motion.h"

namespace popup {

// The pairs of patches (a < b, in order of a then b) that may not touch:
// neither of one body nor of two joined by a hinge (exempt_body_pairs), nor
// a slide patch and the patch its slit is cut in (slit_pair).
std::vector<std::pair<int, int>> pairs_that_may_not_touch(const Mechanism& mechanism);

// The samples of the motion a check with these options runs on (motion.h,
// adaptive_samples).
MotionOptions collision_sampling(const CollisionOptions& options);

}  // namespace popup
