// Small planar and spatial geometry on Eigen types, shared by every concept.
// Units are millimetres on the page; the page centre is the origin, x right,
// y up, z out of the page.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <vector>

namespace popup {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Pose = Eigen::Isometry3d;
// A polygon as its vertices in order, without repeating the first.
using Polygon2 = std::vector<Vec2>;

constexpr double kPi = 3.14159265358979323846;
inline double deg2rad(double degrees) { return degrees * kPi / 180.0; }
inline double rad2deg(double radians) { return radians * 180.0 / kPi; }

// A line through `point` along the unit vector `direction`.
struct Line2 {
  Vec2 point = Vec2::Zero();
  Vec2 direction = Vec2::UnitX();

  Vec2 at(double s) const { return point + s * direction; }
  // Unit normal: the direction turned a quarter counter-clockwise.
  Vec2 normal() const { return {-direction.y(), direction.x()}; }
  double signed_distance(const Vec2& p) const { return normal().dot(p - point); }
  double position(const Vec2& p) const { return direction.dot(p - point); }
};

inline double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
inline Vec3 lift(const Vec2& p, double z = 0.0) { return {p.x(), p.y(), z}; }

// Signed area: positive for counter-clockwise polygons.
double signed_area(const Polygon2& polygon);
// The mean of the vertices: a point inside a convex polygon, enough to tell
// which side of a line a patch lies on.
Vec2 centroid(const Polygon2& polygon);
// True when no two non-adjacent edges touch and no edge has zero length.
bool is_simple(const Polygon2& polygon, double tolerance);
// Even-odd point containment; points on the boundary may go either way.
bool contains(const Polygon2& polygon, const Vec2& point);
// Drops consecutive vertices closer than `tolerance` (and a closing repeat).
Polygon2 remove_duplicate_vertices(const Polygon2& polygon, double tolerance);
// Area of the intersection of two polygons, the second one convex.
double intersection_area_with_convex(const Polygon2& polygon, const Polygon2& convex);
// Clips `polygon` to the half-plane left of the directed line (Sutherland-Hodgman).
Polygon2 clip_to_left_of(const Polygon2& polygon, const Line2& line);
// Triangles (as vertex index triples) covering a simple polygon (ear clipping).
std::vector<std::array<int, 3>> triangulate(const Polygon2& polygon);
// Distance from a point to the segment [a, b], and to a polygon's boundary.
double distance_to_segment(const Vec2& p, const Vec2& a, const Vec2& b);
double distance_to_boundary(const Polygon2& polygon, const Vec2& p);
// Inside, or within `tolerance` of the boundary.
bool inside_or_on(const Polygon2& polygon, const Vec2& p, double tolerance);
// Length of the overlap of two intervals [a0, a1] and [b0, b1] (given in any order).
double interval_overlap(double a0, double a1, double b0, double b1);

// Rigid motion about the line through `point` along the unit `axis`.
Pose rotation_about(const Vec3& point, const Vec3& axis, double angle);
// Signed angle of the rotation part of `pose` about `axis` (unit, in the page plane).
double signed_angle_about(const Pose& pose, const Vec3& axis);

}  // namespace popup
