#include "popup/motion.h"

#include <algorithm>
#include <cmath>

namespace popup {

double drive_angle(double t) { return kPi * std::clamp(t, 0.0, 1.0); }

Pose rotation_about(const Vec3& point, const Vec3& axis, double angle) {
  Pose pose = Pose::Identity();
  pose.linear() = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  pose.translation() = point - pose.linear() * point;
  return pose;
}

double signed_angle_about(const Pose& pose, const Vec3& axis) {
  const Vec3 v = Vec3(-axis.y(), axis.x(), 0.0).normalized();
  const Vec3 w = pose.linear() * v;
  return std::atan2(axis.dot(v.cross(w)), v.dot(w));
}

namespace {

double wrap_follower(double phi) {
  // The physical branch stays in [0, pi]; wrap into [-pi/2, 3pi/2) so that
  // neither end state sits on the wrap-around.
  while (phi < -0.5 * kPi) phi += 2.0 * kPi;
  while (phi >= 1.5 * kPi) phi -= 2.0 * kPi;
  return phi;
}

// Loop closure u2(theta) . u3(phi) = cos(alpha) of the canonical VM:
// A cos(phi) + B sin(phi) = c.
void follower_equation(double alpha, double beta, double theta, double& a, double& b, double& c) {
  const Vec3 u2(std::cos(beta), std::sin(beta) * std::cos(theta), std::sin(beta) * std::sin(theta));
  const Vec3 u4(std::cos(alpha), std::sin(alpha), 0.0);
  const Vec3 u3(std::cos(alpha + beta), std::sin(alpha + beta), 0.0);
  const Vec3 u3_along = u3.dot(u4) * u4;
  a = u2.dot(u3 - u3_along);
  b = u2.dot(u4.cross(u3));
  c = std::cos(alpha) - u2.dot(u3_along);
}

// Rotation taking the orthonormal frame of (a, b) to that of (a2, b2).
Eigen::Matrix3d frame_map(const Vec3& a, const Vec3& b, const Vec3& a2, const Vec3& b2) {
  auto frame = [](const Vec3& x, const Vec3& y) {
    Eigen::Matrix3d f;
    const Vec3 e1 = x.normalized();
    const Vec3 e2 = (y - y.dot(e1) * e1).normalized();
    f.col(0) = e1;
    f.col(1) = e2;
    f.col(2) = e1.cross(e2);
    return f;
  };
  return frame(a2, b2) * frame(a, b).transpose();
}

}  // namespace

double vm_follower_angle(double alpha, double beta, double theta, int branch) {
  if (theta <= 0.0) return 0.0;
  if (theta >= kPi) return kPi;
  double a, b, c;
  follower_equation(alpha, beta, theta, a, b, c);
  const double r = std::hypot(a, b);
  const double w = std::acos(std::clamp(c / r, -1.0, 1.0));
  return wrap_follower(std::atan2(b, a) + branch * w);
}

int vm_branch(double alpha, double beta) {
  const double small = 1e-3;
  const double plus = vm_follower_angle(alpha, beta, small, 1);
  return (plus > 0.0 && plus < 0.5 * kPi) ? 1 : -1;
}

FourBarPoses solve_four_bar(const FourBar& bar, const Pose& input_relative) {
  const Vec3 u1 = lift(bar.hinge_lines[0].direction);
  const double gamma = signed_angle_about(input_relative, u1);
  FourBarPoses out;
  if (bar.type == NodeType::PM) {
    const Vec3 p2 = lift(bar.hinge_lines[1].point);
    out.follower = rotation_about(lift(bar.hinge_lines[3].point), u1, gamma);
    out.coupler = Pose::Identity();
    out.coupler.translation() = input_relative * p2 - p2;
    return out;
  }
  // V-fold: a spherical four-bar about the apex P.
  const Vec3 apex = lift(bar.hinge_lines[0].point);
  const double phi = vm_follower_angle(bar.alpha, bar.beta, std::abs(gamma), bar.branch);
  const double psi = gamma < 0 ? -phi : phi;
  const Vec3 u2 = lift(bar.hinge_lines[1].direction);
  const Vec3 u3 = lift(bar.hinge_lines[2].direction);
  const Vec3 u4 = lift(bar.hinge_lines[3].direction);
  out.follower = rotation_about(apex, u4, psi);
  const Eigen::Matrix3d r2 = input_relative.linear();
  const Eigen::Matrix3d r4 = out.follower.linear();
  out.coupler = Pose::Identity();
  out.coupler.linear() = frame_map(u2, u3, r2 * u2, r4 * u3);
  out.coupler.translation() = apex - out.coupler.linear() * apex;
  return out;
}

std::vector<Pose> body_poses(const Mechanism& mechanism, double t) {
  std::vector<Pose> poses(static_cast<size_t>(mechanism.body_count), Pose::Identity());
  for (size_t i = 0; i < mechanism.four_bars.size(); ++i) {
    const FourBar& bar = mechanism.four_bars[i];
    const Pose& base = poses[bar.bodies[0]];
    Pose input;
    if (static_cast<int>(i) == mechanism.root_bar) {
      const Line2& h1 = bar.hinge_lines[0];
      input = rotation_about(lift(h1.point), lift(h1.direction), bar.lift_sign * drive_angle(t));
      poses[bar.bodies[1]] = base * input;
    } else {
      input = base.inverse() * poses[bar.bodies[1]];
    }
    const FourBarPoses loop = solve_four_bar(bar, input);
    poses[bar.bodies[2]] = base * loop.coupler;
    poses[bar.bodies[3]] = base * loop.follower;
  }
  for (const Slider& slider : mechanism.sliders) {
    const Pose& hinge_pose = poses[slider.hinge_body];
    const Pose slit_in_hinge = hinge_pose.inverse() * poses[slider.slit_body];
    const Vec3 axis = lift(slider.hinge_line.direction);
    const Vec3 origin = lift(slider.hinge_line.point);
    // The slide patch's plane holds its hinge line and the slit line; take
    // the slit point farthest from the hinge axis (for a VM the apex is on it).
    Vec3 best = Vec3::Zero();
    for (double s : {0.0, 1.0}) {
      const Vec3 q = slit_in_hinge * lift(slider.slit_line.at(s)) - origin;
      const Vec3 across = q - q.dot(axis) * axis;
      if (across.norm() > best.norm()) best = across;
    }
    const Vec3 start = lift(slider.towards_slit);
    const double omega = std::atan2(axis.dot(start.cross(best)), start.dot(best));
    poses[slider.body] = hinge_pose * rotation_about(origin, axis, omega);
  }
  return poses;
}

std::vector<Pose> patch_poses(const Mechanism& mechanism, double t) {
  const std::vector<Pose> bodies = body_poses(mechanism, t);
  std::vector<Pose> poses;
  poses.reserve(mechanism.patches.size());
  for (const Patch& patch : mechanism.patches) poses.push_back(bodies[patch.body]);
  return poses;
}

namespace {

std::vector<Vec3> posed_vertices(const Mechanism& mechanism, const std::vector<Pose>& bodies) {
  std::vector<Vec3> out;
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
