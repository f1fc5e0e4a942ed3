#include "popup/motion.h"

#include <algorithm>
#include <cmath>

namespace popup {

namespace {

std::vector<Vec3> posed_vertices(const Mechanism& mechanism, const std::vector<Pose>& bodies) {
  size_t count = 0;
  for (const Patch& patch : mechanism.patches) count += patch.polygon.size();
  std::vector<Vec3> out;
  out.reserve(count);
  for (const Patch& patch : mechanism.patches)
    for (const Vec2& v : patch.polygon) out.push_back(bodies[patch.body] * lift(v));
  return out;
}

double max_displacement(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double worst = 0.0;
  for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, (a[i] - b[i]).norm());
  return worst;
}

}  // namespace

std::vector<double> adaptive_samples(const Mechanism& mechanism, const MotionOptions& options,
                                     double* largest_step_mm, std::vector<std::vector<Pose>>* poses) {
  const int n = std::max(2, options.min_samples);
  std::vector<double> ts(static_cast<size_t>(n));
  std::vector<std::vector<Vec3>> positions(ts.size());
  std::vector<std::vector<Pose>> bodies(poses ? ts.size() : 0);
  auto pose_at = [&](double t, std::vector<Pose>* keep) {
    std::vector<Pose> b = body_poses(mechanism, t);
    std::vector<Vec3> p = posed_vertices(mechanism, b);
    if (keep) *keep = std::move(b);
    return p;
  };
  for (int i = 0; i < n; ++i) {
    ts[i] = static_cast<double>(i) / (n - 1);
    positions[i] = pose_at(ts[i], poses ? &bodies[i] : nullptr);
  }
  // Halve every interval in which some vertex moves too far, until none does.
  bool refined = true;
  while (refined && static_cast<int>(ts.size()) < options.max_samples) {
    refined = false;
    std::vector<double> next_t{ts.front()};
    std::vector<std::vector<Vec3>> next_positions;
    next_positions.reserve(2 * ts.size());
    next_positions.push_back(std::move(positions.front()));
    std::vector<std::vector<Pose>> next_bodies;
    if (poses) next_bodies.push_back(std::move(bodies.front()));
    for (size_t i = 0; i + 1 < ts.size(); ++i) {
      // positions[i] has moved on already: next_positions.back() holds it.
      if (max_displacement(next_positions.back(), positions[i + 1]) > options.max_step_mm &&
          static_cast<int>(ts.size() + next_t.size()) < 2 * options.max_samples) {
        const double mid = 0.5 * (ts[i] + ts[i + 1]);
        next_t.push_back(mid);
        if (poses) next_bodies.emplace_back();
        next_positions.push_back(pose_at(mid, poses ? &next_bodies.back() : nullptr));
        refined = true;
      }
      next_t.push_back(ts[i + 1]);
      next_positions.push_back(std::move(positions[i + 1]));
      if (poses) next_bodies.push_back(std::move(bodies[i + 1]));
    }
    ts.swap(next_t);
    positions.swap(next_positions);
    bodies.swap(next_bodies);
  }
  if (largest_step_mm) {
    *largest_step_mm = 0.0;
    for (size_t i = 0; i + 1 < ts.size(); ++i)
      *largest_step_mm = std::max(*largest_step_mm, max_displacement(positions[i], positions[i + 1]));
  }
  if (poses) poses->swap(bodies);
  return ts;
}

Motion sample_motion(const Mechanism& mechanism, const MotionOptions& options) {
  Motion motion;
  motion.t = adaptive_samples(mechanism, options);
  for (double t : motion.t) motion.poses.push_back(patch_poses(mechanism, t));
  return motion;
}

}  // namespace popup
