#include "popup/collision.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <sstream>

#include "collision_pairs.h"
#include "popup/motion.h"

namespace popup {

std::vector<std::vector<bool>> exempt_body_pairs(const Mechanism& m) {
  const size_t n = static_cast<size_t>(m.body_count);
  std::vector<std::vector<bool>> exempt(n, std::vector<bool>(n, false));
  for (size_t b = 0; b < n; ++b) exempt[b][b] = true;
  auto mark = [&](int a, int b) {
    const int ba = m.patches[a].body, bb = m.patches[b].body;
    exempt[ba][bb] = exempt[bb][ba] = true;
  };
  for (const Hinge& h : m.hinges) mark(h.patches[0], h.patches[1]);
  return exempt;
}

bool slit_pair(const Mechanism& m, int a, int b) {
  for (const Slit& s : m.slits)
    if ((s.patch == a && s.slide_patch == b) || (s.patch == b && s.slide_patch == a)) return true;
  return false;
}

std::vector<std::pair<int, int>> pairs_that_may_not_touch(const Mechanism& m) {
  const auto exempt = exempt_body_pairs(m);
  const size_t n = m.patches.size();
  std::vector<std::pair<int, int>> pairs;
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j)
      if (!exempt[m.patches[i].body][m.patches[j].body] && !slit_pair(m, static_cast<int>(i), static_cast<int>(j)))
        pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
  return pairs;
}

MotionOptions collision_sampling(const CollisionOptions& options) {
  MotionOptions sampling;
  sampling.min_samples = options.min_samples;
  sampling.max_step_mm = options.max_step_mm;
  sampling.max_samples = options.max_samples;
  return sampling;
}

namespace {

struct Box {
  Vec3 lo, hi;
  bool overlaps(const Box& o, double pad) const {
    return (lo.array() - pad <= o.hi.array()).all() && (o.lo.array() - pad <= hi.array()).all();
  }
};

Box box_of(const Vec3* points, size_t n) {
  Box b{points[0], points[0]};
  for (size_t i = 1; i < n; ++i) {
    b.lo = b.lo.cwiseMin(points[i]);
    b.hi = b.hi.cwiseMax(points[i]);
  }
  return b;
}

using Triangle = std::array<Vec3, 3>;

// Shrinks a triangle towards its incentre so that every edge moves inwards
// by `by`, or by half its inradius if it is thinner than that (a sliver still
// takes part); returns false for a degenerate triangle: thinner than
// kDegenerateMm, where rounding decides its normal, it holds no paper (ear
// clipping makes such triangles of collinear vertices).
bool erode(Triangle& tri, double by) {
  const double a = (tri[1] - tri[2]).norm(), b = (tri[2] - tri[0]).norm(), c = (tri[0] - tri[1]).norm();
  const double perimeter = a + b + c;
  const double area = 0.5 * (tri[1] - tri[0]).cross(tri[2] - tri[0]).norm();
  if (perimeter <= 0) return false;
  const double inradius = 2.0 * area / perimeter;
  constexpr double kDegenerateMm = 1e-7;
  if (inradius <= kDegenerateMm) return false;
  by = std::min(by, 0.5 * inradius);
  const Vec3 incentre = (a * tri[0] + b * tri[1] + c * tri[2]) / perimeter;
  const double scale = (inradius - by) / inradius;
  for (Vec3& v : tri) v = incentre + scale * (v - incentre);
  return true;
}

// Segment p->q against a triangle (Moller-Trumbore), interiors only.
bool segment_hits_triangle(const Vec3& p, const Vec3& q, const Triangle& t) {
  const Vec3 dir = q - p;
  const Vec3 e1 = t[1] - t[0], e2 = t[2] - t[0];
  const Vec3 h = dir.cross(e2);
  const double det = e1.dot(h);
  // Parallel (|det| <= 1e-12 |e1| |e2| |dir|, squared to spare the roots):
  // the coplanar test decides.
  if (det * det <= 1e-24 * e1.squaredNorm() * e2.squaredNorm() * dir.squaredNorm()) return false;
  const double inv = 1.0 / det;
  const Vec3 s = p - t[0];
  const double u = inv * s.dot(h);
  if (u <= 0.0 || u >= 1.0) return false;
  const Vec3 qv = s.cross(e1);
  const double v = inv * dir.dot(qv);
  if (v <= 0.0 || u + v >= 1.0) return false;
  const double along = inv * e2.dot(qv);
  return along > 0.0 && along < 1.0;
}

// Two coplanar triangles overlapping with area (separating axis in 2D).
bool coplanar_overlap(const Triangle& a, const Triangle& b, const Vec3& normal) {
  // Project onto the plane's two largest axes.
  int drop = 0;
  normal.cwiseAbs().maxCoeff(&drop);
  const int i = (drop + 1) % 3, j = (drop + 2) % 3;
  auto p2 = [&](const Vec3& v) { return Vec2(v[i], v[j]); };
  const std::array<Vec2, 3> ta{p2(a[0]), p2(a[1]), p2(a[2])}, tb{p2(b[0]), p2(b[1]), p2(b[2])};
  for (const auto* tri : {&ta, &tb}) {
    for (int k = 0; k < 3; ++k) {
      const Vec2 e = (*tri)[(k + 1) % 3] - (*tri)[k];
      const Vec2 axis(-e.y(), e.x());
      double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
      for (const Vec2& v : ta) amin = std::min(amin, axis.dot(v)), amax = std::max(amax, axis.dot(v));
      for (const Vec2& v : tb) bmin = std::min(bmin, axis.dot(v)), bmax = std::max(bmax, axis.dot(v));
      if (amax <= bmin || bmax <= amin) return false;
    }
  }
  return true;
}

// A patch triangle at one sample: already eroded, with its box and normal.
struct PosedTriangle {
  Triangle corners;
  Box box;
  Vec3 normal;
};

// True when the triangle lies on one side of the plane, farther from it
// than `margin`: then no edge of it meets that plane, nor any edge in the
// plane meets it, and (margin being the touch tolerance) the two are not
// coplanar either.
bool off_plane(const Triangle& t, const Vec3& normal, const Vec3& on_plane, double margin) {
  const double d0 = normal.dot(t[0] - on_plane), d1 = normal.dot(t[1] - on_plane), d2 = normal.dot(t[2] - on_plane);
  return std::min({d0, d1, d2}) > margin || std::max({d0, d1, d2}) < -margin;
}

bool triangles_cross(const PosedTriangle& a, const PosedTriangle& b, double tolerance) {
  if (off_plane(b.corners, a.normal, a.corners[0], tolerance) || off_plane(a.corners, b.normal, b.corners[0], tolerance))
    return false;
  if (a.normal.cross(b.normal).norm() < 1e-9 && std::abs(a.normal.dot(b.corners[0] - a.corners[0])) < tolerance)
    return coplanar_overlap(a.corners, b.corners, a.normal);
  for (int k = 0; k < 3; ++k) {
    if (segment_hits_triangle(a.corners[k], a.corners[(k + 1) % 3], b.corners)) return true;
    if (segment_hits_triangle(b.corners[k], b.corners[(k + 1) % 3], a.corners)) return true;
  }
  return false;
}

// Each patch's triangles eroded once, in its own plane: a pose is rigid, so
// eroding there and posing is eroding the posed triangle.
std::vector<std::vector<Triangle>> eroded_triangles(const Mechanism& m, double tolerance) {
  std::vector<std::vector<Triangle>> eroded(m.patches.size());
  for (size_t i = 0; i < m.patches.size(); ++i) {
    const Polygon2& polygon = m.patches[i].polygon;
    for (const auto& t : triangulate(polygon)) {
      Triangle tri{lift(polygon[t[0]]), lift(polygon[t[1]]), lift(polygon[t[2]])};
      if (erode(tri, tolerance)) eroded[i].push_back(tri);
    }
  }
  return eroded;
}

}  // namespace

CollisionReport find_collisions(const Mechanism& m, const CollisionOptions& options) {
  CollisionReport report;
  const size_t n = m.patches.size();
  const std::vector<std::vector<Triangle>> triangles = eroded_triangles(m, options.tolerance_mm);

  const std::vector<double> ts = adaptive_samples(m, collision_sampling(options), &report.largest_step_mm);
  report.samples = static_cast<int>(ts.size());
  report.step_bound_met = report.largest_step_mm <= options.max_step_mm;

  std::map<std::pair<int, int>, Collision> found;
  auto record = [&](int a, int b, double t) {
    auto [it, inserted] = found.try_emplace({a, b});
    if (inserted) {
      it->second.patches[0] = a;
      it->second.patches[1] = b;
      it->second.first_t = t;
    }
    it->second.last_t = t;
  };

  const std::vector<std::pair<int, int>> tested = pairs_that_may_not_touch(m);

  std::vector<std::vector<PosedTriangle>> posed(n);
  std::vector<size_t> posed_at(n, 0);  // the sample a patch's triangles were posed for
  std::vector<Box> boxes(n);
  std::vector<Vec3> world;
  for (size_t s = 1; s + 1 < ts.size(); ++s) {
    const double t = ts[s];
    const std::vector<Pose> poses = body_poses(m, t);
    for (size_t i = 0; i < n; ++i) {
      const Patch& patch = m.patches[i];
      const Pose& pose = poses[patch.body];
      world.clear();
      for (const Vec2& v : patch.polygon) world.push_back(pose * lift(v));
      boxes[i] = box_of(world.data(), world.size());
      if (options.ground_collision && patch.body != 0 && boxes[i].lo.z() < -options.tolerance_mm)
        record(static_cast<int>(i), -1, t);
    }
    // A patch's triangles are posed when its box first meets another's.
    auto posed_triangles = [&](int i) -> const std::vector<PosedTriangle>& {
      if (posed_at[i] == s) return posed[i];
      posed_at[i] = s;
      const Pose& pose = poses[m.patches[i].body];
      const Vec3 normal = pose.linear().col(2);  // the patch plane's (the tests ignore its sign)
      posed[i].resize(triangles[i].size());
      for (size_t k = 0; k < triangles[i].size(); ++k) {
        PosedTriangle& p = posed[i][k];
        for (int c = 0; c < 3; ++c) p.corners[c] = pose * triangles[i][k][c];
        p.box = box_of(p.corners.data(), 3);
        p.normal = normal;
      }
      return posed[i];
    };
    for (const auto& [i, j] : tested) {
      if (!boxes[i].overlaps(boxes[j], 0.0)) continue;
      const std::vector<PosedTriangle>& of_i = posed_triangles(i);
      const std::vector<PosedTriangle>& of_j = posed_triangles(j);
      bool hit = false;
      for (const PosedTriangle& a : of_i) {
        if (!a.box.overlaps(boxes[j], 0.0)) continue;
        for (const PosedTriangle& b : of_j) {
          if (!a.box.overlaps(b.box, 0.0)) continue;
          if (triangles_cross(a, b, options.tolerance_mm)) {
            hit = true;
            break;
          }
        }
        if (hit) break;
      }
      if (hit) record(i, j, t);
    }
  }
  for (const auto& entry : found) report.collisions.push_back(entry.second);
  std::sort(report.collisions.begin(), report.collisions.end(),
            [](const Collision& a, const Collision& b) { return a.first_t < b.first_t; });
  report.collision_free = report.collisions.empty() && (report.step_bound_met || !options.require_step_bound);
  return report;
}

std::vector<std::string> CollisionReport::messages(const Mechanism& m) const {
  auto name = [&](int p) { return p < 0 ? std::string("the page") : describe_patch(m.patches[p]); };
  std::vector<std::string> out;
  for (const Collision& c : collisions) {
    std::ostringstream line;
    line << name(c.patches[0]) << " passes through " << name(c.patches[1]) << " for t in [" << c.first_t << ", "
         << c.last_t << "]";
    out.push_back(line.str());
  }
  if (!step_bound_met) {
    std::ostringstream line;
    line << "the motion was sampled with steps up to " << largest_step_mm
         << " mm (the sample limit was reached): collisions are not ruled out";
    out.push_back(line.str());
  }
  return out;
}

std::string CollisionReport::describe(const Mechanism& m) const {
  std::string out;
  for (const std::string& line : messages(m)) out += line + "\n";
  return out;
}

}  // namespace popup
