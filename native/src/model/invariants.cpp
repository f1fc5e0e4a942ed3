#include "popup/invariants.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace popup {

double hinge_turn(const std::vector<Pose>& poses, const Hinge& hinge) {
  const Pose relative = poses[hinge.patches[0]].inverse() * poses[hinge.patches[1]];
  const Vec3 axis = lift(hinge.line[1] - hinge.line[0]).normalized();
  return signed_angle_about(relative, axis);
}

namespace {

double angle_between(const Vec2& a, const Vec2& b) { return std::acos(std::clamp(a.dot(b), -1.0, 1.0)); }

std::string fmt(double value) {
  std::ostringstream out;
  out.precision(3);
  out << value;
  return out.str();
}

}  // namespace

InvariantReport check_invariants(const Mechanism& m, const Motion& motion, const InvariantTolerances& tol) {
  InvariantReport r;
  for (size_t s = 0; s < motion.t.size(); ++s) {
    const std::vector<Pose>& poses = motion.poses[s];
    for (const Pose& pose : poses)
      r.max_rigidity_error = std::max(
          r.max_rigidity_error, (pose.linear().transpose() * pose.linear() - Eigen::Matrix3d::Identity()).norm() +
                                    std::abs(pose.linear().determinant() - 1.0));
    for (const Hinge& h : m.hinges)
      for (const Vec2& end : h.line)
        r.max_hinge_gap_mm = std::max(r.max_hinge_gap_mm,
                                      (poses[h.patches[0]] * lift(end) - poses[h.patches[1]] * lift(end)).norm());
  }
  for (size_t s : {size_t{0}, motion.t.size() - 1}) {
    for (size_t p = 0; p < m.patches.size(); ++p)
      for (const Vec2& v : m.patches[p].polygon)
        r.max_flatness_mm = std::max(r.max_flatness_mm, std::abs((motion.poses[s][p] * lift(v)).z()));
  }
  const std::vector<Pose>& last = motion.poses.back();
  for (const Hinge& h : m.hinges) {
    if (h.index == 0) continue;  // slide hinges turn by what their slit dictates
    r.max_hinge_turn_error = std::max(r.max_hinge_turn_error, std::abs(std::abs(hinge_turn(last, h)) - kPi));
  }
  for (const FourBar& bar : m.four_bars) {
    if (bar.type != NodeType::VM) continue;
    const Line2* u = bar.hinge_lines;
    const double e14_23 = std::abs(angle_between(u[0].direction, u[3].direction) -
                                   angle_between(u[1].direction, u[2].direction));
    const double e12_34 = std::abs(angle_between(u[0].direction, u[1].direction) -
                                   angle_between(u[2].direction, u[3].direction));
    double apex = 0.0;
    for (int k = 1; k < 4; ++k) apex = std::max(apex, (u[k].point - u[0].point).norm());
    r.max_vm_angle_error = std::max({r.max_vm_angle_error, e14_23, e12_34, apex});
  }
  for (const Slider& s : m.sliders) {
    const FourBar& bar = m.four_bars[s.bar];
    const Line2& h1 = bar.hinge_lines[0];
    for (const Line2* line : {&s.hinge_line, &s.slit_line}) {
      const double err = bar.type == NodeType::PM ? std::abs(cross(line->direction, h1.direction))
                                                  : std::abs(line->signed_distance(h1.point));
      r.max_slide_line_error = std::max(r.max_slide_line_error, err);
    }
  }
  auto require = [&](bool ok, const std::string& what) {
    if (!ok) r.failures.push_back(what);
  };
  require(r.max_rigidity_error <= tol.rigidity, "patches do not stay rigid (error " + fmt(r.max_rigidity_error) + ")");
  require(r.max_hinge_gap_mm <= tol.hinge_gap_mm,
          "a hinge comes apart by " + fmt(r.max_hinge_gap_mm) + " mm during the motion");
  require(r.max_flatness_mm <= tol.flatness_mm,
          "an end state is not flat (a vertex at " + fmt(r.max_flatness_mm) + " mm from the page)");
  require(r.max_hinge_turn_error <= tol.hinge_turn,
          "a mechanism hinge does not turn by exactly pi (off by " + fmt(r.max_hinge_turn_error) + " rad)");
  require(r.max_vm_angle_error <= tol.angle,
          "a V-fold breaks angle(h1,h4) = angle(h2,h3), angle(h1,h2) = angle(h3,h4) or its common apex");
  require(r.max_slide_line_error <= tol.slide_line,
          "a slide hinge or slit is not parallel to its PM's hinges or not through its VM's apex");
  return r;
}

}  // namespace popup
