#include "popup/four_bar.h"

#include <algorithm>
#include <cmath>

namespace popup {

double drive_angle(double t) { return kPi * std::clamp(t, 0.0, 1.0); }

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

}  // namespace popup
