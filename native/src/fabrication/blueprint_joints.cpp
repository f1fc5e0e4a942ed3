#include "blueprint_joints.h"

#include <algorithm>
#include <cmath>

#include "blueprint_geometry.h"
#include "popup/error.h"
#include "popup/motion.h"
#include "popup/polygon_booleans.h"

namespace popup::blueprint_detail {

namespace {

// A trapezoid standing on base a->b towards `normal`: `depth` high, its
// slanted sides at `angle` to the base, the base shortened by `inset` at both ends.
Polygon2 trapezoid(const Vec2& a, const Vec2& b, const Vec2& normal, double depth, double angle, double inset) {
  const Vec2 u = (b - a).normalized();
  const Vec2 p = a + inset * u, q = b - inset * u;
  const double run = depth / std::tan(angle);
  return {p, q, q - run * u + depth * normal, p + run * u + depth * normal};
}

bool polygon_inside(const Polygon2& inner, const Polygon2& outer) {
  for (const Vec2& v : inner)
    if (!inside_or_on(outer, v, 1e-6)) return false;
  // A non-convex outer may still cut through; compare areas.
  return overlap_area(inner, outer) > std::abs(signed_area(inner)) - 1e-6;
}

// True when the segment keeps more than `clearance` from the polygon.
bool clear_of(const Polygon2& polygon, const Segment& s, double clearance) {
  if (contains(polygon, s.a) || contains(polygon, s.b)) return false;
  for (size_t i = 0; i < polygon.size(); ++i) {
    const Vec2& p = polygon[i];
    const Vec2& q = polygon[(i + 1) % polygon.size()];
    const double d1 = cross(q - p, s.a - p), d2 = cross(q - p, s.b - p);
    const double d3 = cross(s.b - s.a, p - s.a), d4 = cross(s.b - s.a, q - s.a);
    if (((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0))) return false;  // they cross
    const double gap = std::min({distance_to_segment(s.a, p, q), distance_to_segment(s.b, p, q),
                                 distance_to_segment(p, s.a, s.b), distance_to_segment(q, s.a, s.b)});
    if (gap <= clearance) return false;
  }
  return true;
}

bool clear_of_all(const Polygon2& polygon, const std::vector<Segment>& slits, double clearance) {
  for (const Segment& s : slits)
    if (!clear_of(polygon, s, clearance)) return false;
  return true;
}

// The largest tab standing on base a->b towards `normal` that fits inside
// `host`, clear of the host's slits, between `min_depth` and `depth` deep
// (plus `extra_depth` for a tab that first passes through a slit).
Polygon2 fit_tab(const Vec2& a, const Vec2& b, const Vec2& normal, const Polygon2& host, double depth,
                 double min_depth, double angle, const std::vector<Segment>& slits, double slit_clearance,
                 double extra_depth = 0.0) {
  const double length = (b - a).norm();
  for (double d : {depth, 0.5 * (depth + min_depth), min_depth})
    for (double slant : {angle, std::max(angle, deg2rad(78.0))})  // steeper sides on a short base
      for (double inset : {0.12, 0.2, 0.3, 0.4}) {
        const double in = std::min(inset * length, 25.0 * inset);  // short ends on long hinges
        const double top = length - 2 * in - 2 * (d + extra_depth) / std::tan(slant);
        if (top < 0.15 * length) continue;
        Polygon2 tab = trapezoid(a, b, normal, d + extra_depth, slant, in);
        if (polygon_inside(tab, host) && clear_of_all(tab, slits, slit_clearance)) return tab;
      }
  return {};
}

// +1 when `mover` swings to the front (+z) of `base` as the mechanism opens, -1 to its back.
int opening_side(const std::vector<std::vector<Pose>>& poses, const Mechanism& m, int mover, int base) {
  double best = 0.0;
  for (const std::vector<Pose>& sample : poses) {
    const Pose relative = sample[base].inverse() * sample[mover];
    const double z = (relative * lift(centroid(m.patches[mover].polygon))).z();
    if (std::abs(z) > std::abs(best)) best = z;
  }
  return best >= 0 ? 1 : -1;
}

// The longest stretch of an edge of p along an edge of q (more than 0.5 mm).
bool shared_edge(const Polygon2& p, const Polygon2& q, Segment& shared) {
  // Refinement rounds a cut outline's vertices to a micrometre, so an edge
  // cut along the other piece may end that far off its line.
  constexpr double kMeetMm = 0.01;
  double longest = 0.5;
  for (size_t i = 0; i < p.size(); ++i) {
    const Segment e{p[i], p[(i + 1) % p.size()]};
    for (size_t k = 0; k < q.size(); ++k) {
      double t0 = 0, t1 = 0;
      if (!collinear_overlap(e, q[k], q[(k + 1) % q.size()], t0, t1, kMeetMm) || t1 - t0 <= longest) continue;
      const Vec2 u = (e.b - e.a).normalized();
      shared = {e.a + t0 * u, e.a + t1 * u};
      longest = t1 - t0;
    }
  }
  return longest > 0.5;
}

}  // namespace

std::vector<std::vector<Pose>> opening_poses(const Design& design) {
  if (!design.motion.poses.empty()) return design.motion.poses;
  std::vector<std::vector<Pose>> poses;
  for (int i = 1; i < 10; ++i) poses.push_back(patch_poses(design.mechanism, i / 10.0));
  return poses;
}

BlueprintJoints::BlueprintJoints(const Design& d, const BlueprintOptions& o)
    : design(d), options(o), m(d.mechanism), poses(opening_poses(d)), tab_angle(deg2rad(o.tab_angle_deg)),
      glue_clearance(std::max(1.0, o.slit_clearance_mm)) {}

void BlueprintJoints::number(const std::vector<int>& order) {
  part_of.assign(m.patches.size(), 0);
  for (size_t i = 0; i < order.size(); ++i) part_of[order[i]] = static_cast<int>(i) + 1;
  make_joints();
}

void BlueprintJoints::make_joints() {
  joints.clear();
  taped.clear();
  butted.clear();
  slits_on.assign(m.patches.size(), {});
  for (const Slit& slit : m.slits) {
    double width = 0.0;
    slits_on[slit.patch].push_back(slide_slit(slit, width));
  }
  add_flat_tab_joints();
  add_hinge_joints();
  add_glue_area_joints();
}

std::string BlueprintJoints::patch_name(int id) const { return popup::patch_name(m.patches[id]); }

std::string BlueprintJoints::piece_name(int id) const { return "piece " + std::to_string(part_of[id]) + " (" + patch_name(id) + ")"; }

bool BlueprintJoints::hinged(int a, int b) const {
  for (const Hinge& h : m.hinges)
    if ((h.patches[0] == a && h.patches[1] == b) || (h.patches[0] == b && h.patches[1] == a)) return true;
  return false;
}

Joint BlueprintJoints::hinge_tab(const Hinge& h, int carrier, int destination) const {
  Joint j;
  j.kind = Joint::HingeTab;
  j.hinge = h.id;
  j.carrier = carrier;
  j.destination = destination;
  j.base = {h.line[0], h.line[1]};
  const Polygon2& cp = m.patches[carrier].polygon;
  const Polygon2& dp = m.patches[destination].polygon;
  if (edge_holding(cp, j.base) < 0) return {};
  const Line2 line{h.line[0], (h.line[1] - h.line[0]).normalized()};
  const int carrier_side = side_of(cp, h.line[0], h.line[1]);
  const int destination_side = side_of(dp, h.line[0], h.line[1]);
  j.mark_face = opening_side(poses, m, carrier, destination);
  double best = 0.0;
  for (int side : {-carrier_side, carrier_side}) {  // unfolded first
    if (destination_side != 0 && side != destination_side) continue;
    const Polygon2 tab = fit_tab(h.line[0], h.line[1], side * line.normal(), dp, options.tab_depth_mm,
                                 options.craft.min_tab_depth_mm, tab_angle, slits_on[destination], glue_clearance);
    double area = tab.empty() ? 0.0 : std::abs(signed_area(tab));
    // Rather not where another tab is glued already.
    for (const Joint& other : joints)
      if (!tab.empty() && other.destination == destination && other.mark_face == j.mark_face)
        area -= 2.0 * overlap_area(tab, other.mark);
    if (!tab.empty() && (j.mark.empty() || area > best + 0.2 * std::abs(best))) {
      best = area;
      j.mark = tab;
    }
  }
  if (j.mark.empty()) return {};
  const bool folded = side_of(j.mark, h.line[0], h.line[1]) == carrier_side;
  if (folded) j.mark_to_tab = reflection(h.line[0], h.line[1]);
  j.tab = mapped(j.mark_to_tab, j.mark);
  // The tab's blank side must meet the glue: folding it over flips it.
  j.tab_half = folded ? -j.mark_face : j.mark_face;
  return j;
}

void BlueprintJoints::add_hinge_joints() {
  for (const Hinge& h : m.hinges) {
    const int a = h.patches[0], b = h.patches[1];
    const int ga = m.patches[a].glued_to, gb = m.patches[b].glued_to;
    if (ga >= 0 && gb >= 0 && hinged(ga, gb)) continue;  // made by the hinge of their hosts
    // The later piece carries the tab onto the earlier, unless the other way fits far better.
    const int later = part_of[a] > part_of[b] ? a : b, earlier = later == a ? b : a;
    Joint preferred = hinge_tab(h, later, earlier), other = hinge_tab(h, earlier, later);
    auto area = [](const Joint& j) { return j.mark.empty() ? 0.0 : std::abs(signed_area(j.mark)); };
    Joint& chosen = area(preferred) >= 0.6 * area(other) && area(preferred) > 0 ? preferred : other;
    if (chosen.mark.empty())
      taped.push_back(h.id);  // no room for a tab deep enough to hold
    else
      joints.push_back(chosen);
  }
}

void BlueprintJoints::add_flat_tab_joints() {
  for (const Patch& p : m.patches) {
    if (p.glued_to < 0 || glue_overlap(p).has_value()) continue;
    const Patch& host = m.patches[p.glued_to];
    Joint j;
    j.carrier = p.id;
    j.destination = host.id;
    if (!shared_edge(p.polygon, host.polygon, j.base))
      throw Error("blueprint: " + piece_name(p.id) + " is glued to " + piece_name(host.id) +
                  " but neither overlaps nor touches it");
    const Line2 line{j.base.a, (j.base.b - j.base.a).normalized()};
    const Vec2 inwards = side_of(host.polygon, j.base.a, j.base.b) * line.normal();
    const int g = p.glued_side >= 0 ? 1 : -1;
    const bool opposite = p.node < 0 || design.tree.nodes[p.node].linkage == LinkageKind::Opposite;
    const std::vector<Segment>& host_slits = slits_on[host.id];
    if (opposite) {
      // Through a slit near the hinge line, glued on the host's other face beyond it.
      j.kind = Joint::SlitTab;
      const double inset = options.slit_inset_mm;
      j.tab = fit_tab(j.base.a, j.base.b, inwards, host.polygon, options.tab_depth_mm,
                      options.craft.min_tab_depth_mm, tab_angle, host_slits, glue_clearance, inset);
      if (!j.tab.empty()) {
        const Line2 slit_line{j.base.a + inset * inwards, line.direction};
        // What lies beyond the slit is glued: the side of the slit line away from the base.
        const Vec2 along = line.normal().dot(inwards) > 0 ? line.direction : Vec2(-line.direction);
        j.mark = clip_to_left_of(j.tab, Line2{slit_line.point, along});
        // The slit spans the tab where it passes, plus clearance.
        double lo = 1e300, hi = -1e300;
        for (size_t k = 0; k < j.tab.size(); ++k) {
          const Vec2& a = j.tab[k];
          const Vec2& b = j.tab[(k + 1) % j.tab.size()];
          const double da = slit_line.signed_distance(a), db = slit_line.signed_distance(b);
          if ((da >= 0) != (db >= 0)) {
            const double pos = slit_line.position(a + (b - a) * (da / (da - db)));
            lo = std::min(lo, pos), hi = std::max(hi, pos);
          }
        }
        j.slit = {slit_line.at(lo - options.slit_clearance_mm), slit_line.at(hi + options.slit_clearance_mm)};
        j.slit_needed = hi - lo;
        if (!inside_or_on(host.polygon, j.slit.a, 1e-6) || !inside_or_on(host.polygon, j.slit.b, 1e-6)) j.tab.clear();
      }
      j.mark_face = -g;
      j.tab_half = -g;
    }
    if (j.tab.empty()) {  // no opposite linkage, or no room for its slit: a flat tab on the host's face
      j.kind = Joint::FlatTab;
      j.tab = fit_tab(j.base.a, j.base.b, inwards, host.polygon, options.tab_depth_mm,
                      options.craft.min_tab_depth_mm, tab_angle, host_slits, glue_clearance);
      j.mark = j.tab;
      j.mark_face = g;
      j.tab_half = g;
    }
    if (j.tab.empty()) {
      butted.push_back({p.id, host.id});  // no room for any tab: taped edge to edge
      continue;
    }
    if (j.kind == Joint::SlitTab) slits_on[host.id].push_back(j.slit);
    joints.push_back(j);
  }
}

std::optional<Polygon2> BlueprintJoints::glue_overlap(const Patch& p) const {
  const std::vector<Polygon2> shared = intersection(p.polygon, m.patches[p.glued_to].polygon);
  const double overlap = shared.empty() ? 0.0 : std::abs(signed_area(shared.front()));
  if (overlap < std::min(1.0, 0.05 * std::abs(signed_area(p.polygon)))) return std::nullopt;
  return shared.front();
}

void BlueprintJoints::add_glue_area_joints() {
  for (const Patch& p : m.patches) {
    if (p.glued_to < 0) continue;
    const std::optional<Polygon2> shared = glue_overlap(p);
    if (!shared) continue;
    Joint j;
    j.kind = Joint::GlueArea;
    j.carrier = p.id;
    j.destination = p.glued_to;
    j.mark = *shared;
    j.mark_face = p.glued_side >= 0 ? 1 : -1;
    j.carrier_face = -j.mark_face;
    const double whole = std::abs(signed_area(j.mark));
    std::vector<Segment> slits = slits_on[j.destination];
    slits.insert(slits.end(), slits_on[j.carrier].begin(), slits_on[j.carrier].end());
    for (const Segment& slit : slits) {
      if (clear_of(j.mark, slit, glue_clearance)) continue;
      // Keep the larger side of a band along the slit.
      const Vec2 u = (slit.b - slit.a).normalized(), n(-u.y(), u.x());
      const double band = glue_clearance + 0.05;
      const Polygon2 left = clip_to_left_of(j.mark, Line2{slit.a + band * n, u});
      const Polygon2 right = clip_to_left_of(j.mark, Line2{slit.a - band * n, -u});
      const double left_area = left.size() < 3 ? 0.0 : std::abs(signed_area(left));
      const double right_area = right.size() < 3 ? 0.0 : std::abs(signed_area(right));
      j.mark = left_area >= right_area ? left : right;
    }
    const double kept = j.mark.size() < 3 ? 0.0 : std::abs(signed_area(j.mark));
    const double enough = std::min(0.25 * whole, std::pow(options.craft.min_tab_depth_mm, 2));
    if (kept < enough || !clear_of_all(j.mark, slits, 0.5 * glue_clearance))
      throw Error("blueprint: " + piece_name(p.id) + " is glued onto " + piece_name(j.destination) + " over " +
                  fmt(whole) + " mm^2, but a slit crosses that area and only " + fmt(kept) +
                  " mm^2 of it lies clear of the slit: glue there would close the slit. Move or shrink the "
                  "glued patch in the design so that it leaves the slit free");
    joints.push_back(j);
  }
}

Segment BlueprintJoints::slide_slit(const Slit& s, double& width) const {
  const Patch& slide = m.patches[s.slide_patch];
  width = 0.0;
  for (const Hinge& h : m.hinges)
    if (h.patches[1] == slide.id || h.patches[0] == slide.id) width = std::max(width, (h.line[1] - h.line[0]).norm());
  const Vec2 mid = 0.5 * (s.line[0] + s.line[1]);
  const Vec2 u = (s.line[1] - s.line[0]).normalized();
  const double wanted = 0.5 * std::max((s.line[1] - s.line[0]).norm(), width + 2 * options.slit_clearance_mm);
  // How far the slit's line runs inside the patch either way from its
  // middle: to the nearest edge it crosses (refined patches need not be convex).
  const Polygon2& host = m.patches[s.patch].polygon;
  double lo = -wanted, hi = wanted;
  for (size_t k = 0; k < host.size(); ++k) {
    const Vec2 a = host[k], e = host[(k + 1) % host.size()] - a;
    const double denominator = cross(u, e);
    if (std::abs(denominator) < 1e-12) continue;
    const double along = cross(a - mid, e) / denominator;  // on the slit's line
    const double on_edge = cross(a - mid, u) / denominator;  // on the edge, 0..1
    if (on_edge < 0.0 || on_edge > 1.0) continue;
    if (along < 0) lo = std::max(lo, along);
    else hi = std::min(hi, along);
  }
  if (hi - lo < std::max(width, (s.line[1] - s.line[0]).norm()) - 1e-6)
    throw Error("blueprint: the slit for " + piece_name(slide.id) + " (at least " + fmt(width) +
                " mm) does not fit on " + piece_name(s.patch));
  return {mid + lo * u, mid + hi * u};
}

}  // namespace popup::blueprint_detail
