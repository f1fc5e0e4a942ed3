// Sampled motions: the states t at which a pop-up is looked at (adaptive,
// so no vertex jumps far between neighbours) and its patches' poses there.
#pragma once

#include <vector>

#include "popup/mechanism.h"

namespace popup {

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
