#include "popup/geometry.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace popup {

double signed_area(const Polygon2& polygon) {
  double twice = 0.0;
  const size_t n = polygon.size();
  for (size_t i = 0; i < n; ++i) twice += cross(polygon[i], polygon[(i + 1) % n]);
  return 0.5 * twice;
}

namespace {

// Orientation of c relative to the directed segment a->b, with a tolerance
// scaled by the segment length.
int orientation(const Vec2& a, const Vec2& b, const Vec2& c, double tolerance) {
  const double value = cross(b - a, c - a);
  const double scale = std::max((b - a).norm(), 1e-300);
  if (value > tolerance * scale) return 1;
  if (value < -tolerance * scale) return -1;
  return 0;
}

bool on_segment(const Vec2& a, const Vec2& b, const Vec2& p, double tolerance) {
  return p.x() >= std::min(a.x(), b.x()) - tolerance && p.x() <= std::max(a.x(), b.x()) + tolerance &&
         p.y() >= std::min(a.y(), b.y()) - tolerance && p.y() <= std::max(a.y(), b.y()) + tolerance;
}

bool segments_touch(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d, double tolerance) {
  const int o1 = orientation(a, b, c, tolerance), o2 = orientation(a, b, d, tolerance);
  const int o3 = orientation(c, d, a, tolerance), o4 = orientation(c, d, b, tolerance);
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;
  if (o1 == 0 && on_segment(a, b, c, tolerance)) return true;
  if (o2 == 0 && on_segment(a, b, d, tolerance)) return true;
  if (o3 == 0 && on_segment(c, d, a, tolerance)) return true;
  if (o4 == 0 && on_segment(c, d, b, tolerance)) return true;
  return false;
}

}  // namespace

Vec2 centroid(const Polygon2& polygon) {
  Vec2 sum = Vec2::Zero();
  for (const Vec2& v : polygon) sum += v;
  return sum / static_cast<double>(polygon.size());
}

bool is_simple(const Polygon2& polygon, double tolerance) {
  const size_t n = polygon.size();
  if (n < 3) return false;
  for (size_t i = 0; i < n; ++i)
    if ((polygon[(i + 1) % n] - polygon[i]).norm() <= tolerance) return false;
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      const bool adjacent = j == i + 1 || (i == 0 && j == n - 1);
      if (adjacent) continue;
      if (segments_touch(polygon[i], polygon[(i + 1) % n], polygon[j], polygon[(j + 1) % n], tolerance))
        return false;
    }
  }
  // Adjacent edges folding back onto each other.
  for (size_t i = 0; i < n; ++i) {
    const Vec2& prev = polygon[(i + n - 1) % n];
    const Vec2& here = polygon[i];
    const Vec2& next = polygon[(i + 1) % n];
    if (orientation(prev, here, next, tolerance) == 0 && (next - here).dot(prev - here) > 0) return false;
  }
  return std::abs(signed_area(polygon)) > tolerance * tolerance;
}

bool contains(const Polygon2& polygon, const Vec2& point) {
  bool inside = false;
  const size_t n = polygon.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2& a = polygon[i];
    const Vec2& b = polygon[j];
    if ((a.y() > point.y()) != (b.y() > point.y())) {
      const double x = a.x() + (point.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (point.x() < x) inside = !inside;
    }
  }
  return inside;
}

Polygon2 remove_duplicate_vertices(const Polygon2& polygon, double tolerance) {
  Polygon2 out;
  for (const Vec2& p : polygon)
    if (out.empty() || (p - out.back()).norm() > tolerance) out.push_back(p);
  while (out.size() > 1 && (out.front() - out.back()).norm() <= tolerance) out.pop_back();
  return out;
}

Polygon2 clip_to_left_of(const Polygon2& polygon, const Line2& line) {
  Polygon2 out;
  const size_t n = polygon.size();
  for (size_t i = 0; i < n; ++i) {
    const Vec2& a = polygon[i];
    const Vec2& b = polygon[(i + 1) % n];
    const double da = line.signed_distance(a), db = line.signed_distance(b);
    if (da >= 0) out.push_back(a);
    if ((da >= 0) != (db >= 0)) out.push_back(a + (b - a) * (da / (da - db)));
  }
  return out;
}

double intersection_area_with_convex(const Polygon2& polygon, const Polygon2& convex) {
  Polygon2 clipped = polygon;
  const bool ccw = signed_area(convex) > 0;
  const size_t n = convex.size();
  for (size_t i = 0; i < n && !clipped.empty(); ++i) {
    Vec2 a = convex[i], b = convex[(i + 1) % n];
    if (!ccw) std::swap(a, b);
    const Vec2 d = b - a;
    if (d.norm() == 0) continue;
    clipped = clip_to_left_of(clipped, Line2{a, d.normalized()});
  }
  return clipped.size() < 3 ? 0.0 : std::abs(signed_area(clipped));
}

std::vector<std::array<int, 3>> triangulate(const Polygon2& polygon) {
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> remaining(polygon.size());
  for (size_t i = 0; i < polygon.size(); ++i) remaining[i] = static_cast<int>(i);
  const double orientation_sign = signed_area(polygon) >= 0 ? 1.0 : -1.0;
  auto is_ear = [&](size_t k) {
    const size_t m = remaining.size();
    const Vec2& a = polygon[remaining[(k + m - 1) % m]];
    const Vec2& b = polygon[remaining[k]];
    const Vec2& c = polygon[remaining[(k + 1) % m]];
    if (orientation_sign * cross(b - a, c - b) <= 0) return false;
    for (size_t j = 0; j < m; ++j) {
      if (j == k || j == (k + 1) % m || j == (k + m - 1) % m) continue;
      const Vec2& p = polygon[remaining[j]];
      const double s1 = orientation_sign * cross(b - a, p - a);
      const double s2 = orientation_sign * cross(c - b, p - b);
      const double s3 = orientation_sign * cross(a - c, p - c);
      if (s1 >= 0 && s2 >= 0 && s3 >= 0) return false;
    }
    return true;
  };
  while (remaining.size() > 3) {
    const size_t m = remaining.size();
    size_t ear = m;
    for (size_t k = 0; k < m; ++k) {
      if (is_ear(k)) {
        ear = k;
        break;
      }
    }
    if (ear == m) ear = 0;  // numerically degenerate: cut anyway rather than loop
    triangles.push_back({remaining[(ear + m - 1) % m], remaining[ear], remaining[(ear + 1) % m]});
    remaining.erase(remaining.begin() + static_cast<long>(ear));
  }
  if (remaining.size() == 3) triangles.push_back({remaining[0], remaining[1], remaining[2]});
  return triangles;
}

double interval_overlap(double a0, double a1, double b0, double b1) {
  if (a0 > a1) std::swap(a0, a1);
  if (b0 > b1) std::swap(b0, b1);
  return std::max(0.0, std::min(a1, b1) - std::max(a0, b0));
}

double distance_to_segment(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + s * ab)).norm();
}

double distance_to_boundary(const Polygon2& polygon, const Vec2& p) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < polygon.size(); ++i)
    best = std::min(best, distance_to_segment(p, polygon[i], polygon[(i + 1) % polygon.size()]));
  return best;
}

bool inside_or_on(const Polygon2& polygon, const Vec2& p, double tolerance) {
  return contains(polygon, p) || distance_to_boundary(polygon, p) <= tolerance;
}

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

}  // namespace popup
