// Forward kinematics of the whole tree in one pass from the root, closed
// form at every step (no iterative solving), and sampled motions.
#pragma once

#include <vector>

#include "popup/mechanism.h"

namespace popup {

// Pose of every body at state t in [0, 1]; body 0 (the ground) is the identity.
std::vector<Pose> body_poses(const Mechanism& mechanism, double t);
// Pose of every patch at t (the pose of its body).
std::vector<Pose> patch_poses(const Mechanism& mechanism, double t);

struct MotionOptions {
  int min_samples = 64;
  // Samples are added until no patch vertex moves more than this between
  // consecutive samples.
  double max_step_mm = 1.0;
  int max_samples = 20000;
};

struct Motion {
  std::vector<double> t;
  std::vector<std::vector<Pose>> poses;  // [sample][patch]
};

Motion sample_motion(const Mechanism& mechanism, const MotionOptions& options = {});
// State parameters 0 = t0 < ... < tn = 1, uniform at first and refined where
// some vertex would move more than max_step_mm between neighbours.
// `largest_step_mm`, when given, receives the largest vertex step left
// between neighbours (above max_step_mm only when max_samples cut it short);
// `poses`, when given, the body poses at every sample.
std::vector<double> adaptive_samples(const Mechanism& mechanism, const MotionOptions& options,
                                     double* largest_step_mm = nullptr,
                                     std::vector<std::vector<Pose>>* poses = nullptr);

}  // namespace popup

namespace popup {

// Rigid motion about the line through `point` along the unit `axis`.
Pose rotation_about(const Vec3& point, const Vec3& axis, double angle);
// Signed angle of the rotation part of `pose` about `axis` (unit, in the page plane).
double signed_angle_about(const Pose& pose, const Vec3& axis);

struct FourBarPoses {
  Pose coupler;   // T3 relative to T1
  Pose follower;  // T4 relative to T1
};
// Closes the loop: given T2 relative to T1 (a rotation about h1), the poses of
// T3 and T4 relative to T1.
FourBarPoses solve_four_bar(const FourBar& bar, const Pose& input_relative);

}  // namespace popup
