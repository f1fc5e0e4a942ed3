#include "popup/blueprint.h"

#include "popup/polygon_booleans.h"

#include <algorithm>
#include <bitset>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>

#include "popup/collision.h"
#include "popup/error.h"
#include "popup/flat_state.h"
#include "popup/motion.h"

namespace popup {

const char* to_string(Paper paper) { return paper == Paper::A4 ? "a4" : "letter"; }

Paper paper_from_string(const std::string& name) {
  if (name == "a4" || name == "A4") return Paper::A4;
  if (name == "letter" || name == "Letter") return Paper::Letter;
  throw Error("unknown paper '" + name + "': choose a4 or letter");
}

const char* to_string(FoldKind kind) { return kind == FoldKind::Mountain ? "mountain" : "valley"; }

void BlueprintOptions::validate() const {
  auto check = [](bool ok, const std::string& message) {
    if (!ok) throw Error("blueprint: " + message);
  };
  check(margin_mm >= 0 && margin_mm <= 40, "margin must be 0 to 40 mm");
  check(footer_mm >= 8 && footer_mm <= 40, "footer must be 8 to 40 mm");
  check(gap_mm >= 1 && gap_mm <= 20, "the gap between pieces must be 1 to 20 mm");
  check(tab_depth_mm >= craft.min_tab_depth_mm && tab_depth_mm <= 30,
        "tab depth must be " + std::to_string(std::lround(craft.min_tab_depth_mm)) + " to 30 mm (a shallower tab does not hold)");
  check(tab_angle_deg >= 30 && tab_angle_deg <= 90, "tab angle must be 30 to 90 degrees");
  check(slit_clearance_mm >= 0 && slit_clearance_mm <= 10, "slit clearance must be 0 to 10 mm");
  check(slit_inset_mm >= 1 && slit_inset_mm <= 20, "slit inset must be 1 to 20 mm");
  check(dpi >= 30 && dpi <= 1200, "dpi must be 30 to 1200, not " + std::to_string(dpi));
}

int Blueprint::piece_count() const {
  int n = 0;
  for (const BlueprintPage& page : pages) n += static_cast<int>(page.pieces.size());
  return n;
}

Eigen::AlignedBox2d Blueprint::printable() const {
  return Eigen::AlignedBox2d(Vec2(margin_mm, margin_mm), Vec2(width_mm - margin_mm, height_mm - margin_mm - footer_mm));
}

double Blueprint::fill() const {
  double used = 0.0;
  for (const BlueprintPage& page : pages)
    for (const Piece& piece : page.pieces) {
      for (const PieceFace& face : piece.faces) used += std::abs(signed_area(face.outline));
      for (const GlueTab& tab : piece.tabs) used += std::abs(signed_area(tab.outline));
    }
  const double sheets = static_cast<double>(pages.size()) * printable().volume();
  return sheets > 0 ? used / sheets : 0.0;
}

double overlap_area(const Polygon2& a, const Polygon2& b) {
  double area = 0.0;
  for (const std::array<int, 3>& t : triangulate(b))
    area += intersection_area_with_convex(a, Polygon2{b[t[0]], b[t[1]], b[t[2]]});
  return area;
}

namespace {

constexpr double kTolerance = 1e-6;
constexpr double kOverlapMm2 = 0.01;     // pieces touching along an edge share no more than this
constexpr double kCaptionMm = 3.5;        // caption text height
constexpr double kCaptionCharMm = 2.1;    // generous width of one caption character
constexpr size_t kLineChars = 112;        // assembly text wrap width

std::string fmt(double v, int decimals = 1) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(decimals);
  out << v;
  return out.str();
}

Polygon2 mapped(const Affine2& f, const Polygon2& polygon) {
  Polygon2 out;
  for (const Vec2& v : polygon) out.push_back(f(v));
  return out;
}

Segment mapped(const Affine2& f, const Segment& s) { return {f(s.a), f(s.b)}; }

// The reflection across the line through a and b.
Affine2 reflection(const Vec2& a, const Vec2& b) {
  const Vec2 d = (b - a).normalized();
  Affine2 r;
  r.linear = 2.0 * d * d.transpose() - Eigen::Matrix2d::Identity();
  r.offset = a - r.linear * a;
  return r;
}

Affine2 rotation(double angle) {
  Affine2 r;
  r.linear << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  return r;
}

Affine2 translation(const Vec2& t) {
  Affine2 r;
  r.offset = t;
  return r;
}

// Flat layout (y up) to sheet (y down), seen from the front: no mirror.
Affine2 flat_to_sheet() {
  Affine2 f;
  f.linear << 1, 0, 0, -1;
  return f;
}

// The side of the line a->b the polygon lies on: +1 left, -1 right, 0 both.
int side_of(const Polygon2& polygon, const Vec2& a, const Vec2& b) {
  const Line2 line{a, (b - a).normalized()};
  bool left = false, right = false;
  for (const Vec2& v : polygon) {
    const double d = line.signed_distance(v);
    left = left || d > kTolerance;
    right = right || d < -kTolerance;
  }
  return left && right ? 0 : left ? 1 : -1;
}

// The part of segment s that lies along edge a-b (collinear), as positions on s; empty when none.
bool collinear_overlap(const Segment& s, const Vec2& a, const Vec2& b, double& t0, double& t1) {
  const double len = s.length();
  if (len < kTolerance) return false;
  const Line2 line{s.a, (s.b - s.a) / len};
  if (std::abs(line.signed_distance(a)) > kTolerance || std::abs(line.signed_distance(b)) > kTolerance) return false;
  const double pa = line.position(a), pb = line.position(b);
  t0 = std::max(0.0, std::min(pa, pb));
  t1 = std::min(len, std::max(pa, pb));
  return t1 - t0 > kTolerance;
}

// Which polygon edge contains the segment, or -1.
int edge_holding(const Polygon2& polygon, const Segment& s) {
  const size_t n = polygon.size();
  for (size_t i = 0; i < n; ++i) {
    double t0 = 0, t1 = 0;
    if (collinear_overlap(s, polygon[i], polygon[(i + 1) % n], t0, t1) && t0 < kTolerance &&
        t1 > s.length() - kTolerance)
      return static_cast<int>(i);
  }
  return -1;
}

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

// Poses that show which way each patch turns as the mechanism opens: the
// design's sampled motion, or a few states when it has none.
std::vector<std::vector<Pose>> opening_poses(const Design& design) {
  if (!design.motion.poses.empty()) return design.motion.poses;
  std::vector<std::vector<Pose>> poses;
  for (int i = 1; i < 10; ++i) poses.push_back(patch_poses(design.mechanism, i / 10.0));
  return poses;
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

// Everything of a piece that is paper: faces and tabs.
std::vector<Polygon2> paper_of(const Piece& piece) {
  std::vector<Polygon2> parts;
  for (const PieceFace& f : piece.faces) parts.push_back(f.outline);
  for (const GlueTab& t : piece.tabs) parts.push_back(t.outline);
  return parts;
}

std::vector<Vec2> points_of(const Piece& piece) {
  std::vector<Vec2> points;
  for (const Polygon2& part : paper_of(piece)) points.insert(points.end(), part.begin(), part.end());
  return points;
}

Eigen::AlignedBox2d box_of(const std::vector<Vec2>& points) {
  Eigen::AlignedBox2d box;
  for (const Vec2& v : points) box.extend(v);
  return box;
}

void transform(Piece& piece, const Affine2& f) {
  for (std::vector<PieceFace>* faces : {&piece.faces, &piece.back_side})
    for (PieceFace& face : *faces) {
      face.outline = mapped(f, face.outline);
      face.from_flat = f * face.from_flat;
    }
  for (GlueTab& t : piece.tabs) {
    t.outline = mapped(f, t.outline);
    t.base = mapped(f, t.base);
    t.from_destination = f * t.from_destination;
  }
  for (FoldLine& l : piece.folds) l.line = mapped(f, l.line);
  for (GlueMark& g : piece.marks) g.outline = mapped(f, g.outline);
  for (SlitCut& s : piece.slits) s.line = mapped(f, s.line);
  for (Segment& s : piece.flap_edges) s = mapped(f, s);
  for (Vec2& v : piece.registration) v = f(v);
  for (Polygon2& c : piece.cut) c = mapped(f, c);
  piece.caption_at = f(piece.caption_at);
}

std::string caption(const Piece& piece) { return std::to_string(piece.part) + "  " + piece.name; }
double caption_width(const Piece& piece) { return kCaptionCharMm * static_cast<double>(caption(piece).size()); }

// Moves the piece's box corner to the origin, with its caption above it.
void settle(Piece& piece) {
  Eigen::AlignedBox2d box = box_of(points_of(piece));
  transform(piece, translation(Vec2(-box.min().x(), -box.min().y() + kCaptionMm + 1.5)));
  piece.caption_at = Vec2(0.0, kCaptionMm);
  box = box_of(points_of(piece));
  piece.bounds = Eigen::AlignedBox2d(Vec2::Zero(), Vec2(std::max(box.max().x(), caption_width(piece)), box.max().y()));
}


// How one piece is joined to another.
struct Joint {
  enum Kind { HingeTab, GlueArea, FlatTab, SlitTab } kind = HingeTab;
  int hinge = -1;
  int carrier = -1;      // the patch with the tab (GlueArea: the glued patch)
  int destination = -1;  // the patch it is glued onto
  Segment base;          // flat layout: the tab's base on the carrier
  Polygon2 tab;          // flat layout, the carrier's frame: the tab as printed, base first
  int tab_half = 1;      // the carrier half it hangs on: +1 front, -1 reverse
  Polygon2 mark;         // flat layout: where it is glued on the destination
  Affine2 mark_to_tab;   // the mark onto the tab as printed (a reflection when it folds over)
  int mark_face = 1;
  int carrier_face = 1;  // GlueArea: the carrier's face glued over the same area
  Segment slit;          // SlitTab: on the destination
  double slit_needed = 0.0;  // SlitTab: the tab's width where it passes
  std::string label;
};

struct Layouter {
  const Design& design;
  const BlueprintOptions& options;
  const Mechanism& m;
  std::vector<std::vector<Pose>> poses;
  std::vector<Joint> joints;
  std::vector<int> taped;    // hinges too short for a tab
  std::vector<std::pair<int, int>> butted;  // glued patches with no room for a tab, and their hosts
  std::vector<int> part_of;  // patch -> part number
  double tab_angle;
  // Every slit cut in each patch (flat layout): the slide patches' and those
  // the flat tabs of opposite linkages pass through. No glue may close them.
  std::vector<std::vector<Segment>> slits_on;
  double glue_clearance;     // glue keeps this far from a slit

  Layouter(const Design& d, const BlueprintOptions& o)
      : design(d), options(o), m(d.mechanism), poses(opening_poses(d)), tab_angle(deg2rad(o.tab_angle_deg)),
        glue_clearance(std::max(1.0, o.slit_clearance_mm)) {}

  // Every joint is made afresh for a new numbering (which piece carries a
  // hinge's tab follows the part numbers).
  void make_joints() {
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

  std::string patch_name(int id) const { return popup::patch_name(m.patches[id]); }
  std::string piece_name(int id) const { return "piece " + std::to_string(part_of[id]) + " (" + patch_name(id) + ")"; }

  bool hinged(int a, int b) const {
    for (const Hinge& h : m.hinges)
      if ((h.patches[0] == a && h.patches[1] == b) || (h.patches[0] == b && h.patches[1] == a)) return true;
    return false;
  }

  // A tab on `carrier` along the hinge segment, glued onto `destination`;
  // empty when the carrier does not end at the hinge or nothing fits.
  Joint hinge_tab(const Hinge& h, int carrier, int destination) const {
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

  void add_hinge_joints() {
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

  // The glued patches that only extend their host across a hinge line: a
  // flat tab over the edge they share, through a slit for an opposite linkage.
  void add_flat_tab_joints() {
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

  // Where a glued patch overlaps its host enough to be glued flat there: the
  // largest piece of their overlap (the host may be non-convex once refined).
  std::optional<Polygon2> glue_overlap(const Patch& p) const {
    const std::vector<Polygon2> shared = intersection(p.polygon, m.patches[p.glued_to].polygon);
    const double overlap = shared.empty() ? 0.0 : std::abs(signed_area(shared.front()));
    if (overlap < std::min(1.0, 0.05 * std::abs(signed_area(p.polygon)))) return std::nullopt;
    return shared.front();
  }

  // Glued flat where they overlap, the glue cut back from every slit in
  // either patch so that none is closed.
  void add_glue_area_joints() {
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

  static bool shared_edge(const Polygon2& p, const Polygon2& q, Segment& shared) {
    double longest = 0.5;
    for (size_t i = 0; i < p.size(); ++i) {
      const Segment e{p[i], p[(i + 1) % p.size()]};
      for (size_t k = 0; k < q.size(); ++k) {
        double t0 = 0, t1 = 0;
        if (!collinear_overlap(e, q[k], q[(k + 1) % q.size()], t0, t1) || t1 - t0 <= longest) continue;
        const Vec2 u = (e.b - e.a).normalized();
        shared = {e.a + t0 * u, e.a + t1 * u};
        longest = t1 - t0;
      }
    }
    return longest > 0.5;
  }

  // --- pieces ---------------------------------------------------------------

  // The edges of a patch that hinges, tabs or flat tabs use.
  std::vector<Segment> busy_segments(int patch) const {
    std::vector<Segment> busy;
    for (const Hinge& h : m.hinges)
      if (h.patches[0] == patch || h.patches[1] == patch) busy.push_back({h.line[0], h.line[1]});
    for (const Joint& j : joints)
      if (j.carrier == patch && j.kind != Joint::GlueArea) busy.push_back(j.base);
    return busy;
  }

  // Two points well apart inside a patch: crosses there on its front and its
  // reverse, printed apart, pierced and laid on each other, line the two up.
  static std::vector<Vec2> registration_points(const Polygon2& polygon) {
    std::vector<Vec2> centres;
    for (const std::array<int, 3>& t : triangulate(polygon))
      centres.push_back((polygon[t[0]] + polygon[t[1]] + polygon[t[2]]) / 3.0);
    std::vector<Vec2> best{centres.front(), centres.front()};
    for (const Vec2& a : centres)
      for (const Vec2& b : centres)
        if ((a - b).norm() > (best[0] - best[1]).norm()) best = {a, b};
    return best;
  }

  static constexpr int kSingle = -1;  // build_piece: front only (the ground)
  static constexpr int kApart = -2;   // build_piece: front and reverse side by side, apart
  static constexpr int kDuplex = -3;  // build_piece: one layer, its reverse on the sheet's other side

  // `fold_edge`: the patch edge the reverse is mirrored across, or kSingle, or kApart.
  Piece build_piece(int patch, int fold_edge) const {
    const Patch& p = m.patches[patch];
    Piece piece;
    piece.patch = patch;
    piece.part = part_of[patch];
    piece.name = patch_name(patch);
    const Affine2 front = flat_to_sheet();
    piece.faces.push_back({1, mapped(front, p.polygon), front, "", Vec2::Zero(), Vec2::Zero()});
    Affine2 back;
    const bool duplex = fold_edge == kDuplex;
    const bool two_sided = fold_edge != kSingle && !duplex;
    if (duplex) piece.back_side.push_back({-1, piece.faces.front().outline, front, "", Vec2::Zero(), Vec2::Zero()});
    if (fold_edge >= 0) {
      const Vec2 a = p.polygon[fold_edge], b = p.polygon[(fold_edge + 1) % p.polygon.size()];
      back = front * reflection(a, b);
      piece.folds.push_back({{front(a), front(b)}, FoldKind::Mountain});
    } else if (fold_edge == kApart) {
      // No fold fits: the reverse, with its tabs, mirrored across an upright
      // line clear of the front and its tabs, to be glued on by eye.
      double patch_reach = -1e300;
      for (const Vec2& v : p.polygon) patch_reach = std::max(patch_reach, v.x());
      double front_reach = patch_reach, back_reach = patch_reach;  // rightmost x, with each half's tabs
      for (const Joint& j : joints) {
        if (j.carrier != patch || j.kind == Joint::GlueArea) continue;
        double& reach = j.tab_half > 0 ? front_reach : back_reach;
        for (const Vec2& v : j.tab) reach = std::max(reach, v.x());
      }
      const double x = 0.5 * (front_reach + back_reach + options.gap_mm);
      back = front * reflection(Vec2(x, 0), Vec2(x, 1));
    }
    if (two_sided) {
      Polygon2 outline = mapped(back, p.polygon);
      std::reverse(outline.begin(), outline.end());
      piece.faces.push_back({-1, outline, back, "", Vec2::Zero(), Vec2::Zero()});
    }
    if (fold_edge == kApart)
      for (const Vec2& v : registration_points(p.polygon)) {
        piece.registration.push_back(front(v));
        piece.registration.push_back(back(v));
      }
    auto half = [&](int face) { return face > 0 || !two_sided ? front : back; };
    for (const Joint& j : joints) {
      if (j.carrier == patch && j.kind != Joint::GlueArea) {
        GlueTab tab;
        tab.label = j.label;
        tab.outline = mapped(half(j.tab_half), j.tab);
        tab.base = {tab.outline[0], tab.outline[1]};  // a trapezoid's first edge stands on the piece
        tab.hinge = j.hinge;
        tab.destination_part = part_of[j.destination];
        tab.destination_patch = j.destination;
        tab.destination_face = j.mark_face;
        tab.covers_face = j.kind != Joint::SlitTab;
        tab.from_destination = half(j.tab_half) * j.mark_to_tab;
        tab.side = duplex ? j.tab_half : 1;
        piece.tabs.push_back(tab);
        if (j.kind == Joint::HingeTab)
          piece.folds.push_back({tab.base, FoldKind::Valley});
        else
          piece.flap_edges.push_back(tab.base);
      }
      if (j.carrier == patch && j.kind == Joint::GlueArea)
        piece.marks.push_back(mark(j.label, j.mark, j.carrier_face, part_of[j.destination], half, two_sided, true, duplex));
      if (j.destination == patch) {
        piece.marks.push_back(mark(j.label, j.mark, j.mark_face, part_of[j.carrier], half, two_sided, false, duplex));
        if (j.kind == Joint::SlitTab) add_slit(piece, j.slit, -1, j.slit_needed, half, two_sided, j.label);
      }
    }
    for (const Slit& s : m.slits)
      if (s.patch == patch) add_slide_slit(piece, s, half, two_sided);
    return piece;
  }

  template <typename Half>
  static GlueMark mark(const std::string& label, const Polygon2& region, int face, int from_part, const Half& half,
                       bool two_sided, bool own, bool duplex) {
    GlueMark g;
    g.label = label;
    g.own = own;
    g.side = duplex ? face : 1;
    g.outline = mapped(half(face), region);
    g.from_part = from_part;
    g.underneath = face < 0 && !two_sided && !duplex;
    return g;
  }

  // A cut through both layers: drawn on both halves, which meet when folded.
  template <typename Half>
  static void add_slit(Piece& piece, const Segment& flat, int slide_patch, double needed, const Half& half,
                       bool two_sided, const std::string& tab_label = "") {
    for (int face : {1, -1}) {
      if (face < 0 && !two_sided) break;
      piece.slits.push_back({mapped(half(face), flat), slide_patch, needed, tab_label});
    }
  }

  // The design's slit, lengthened to the slide patch's width plus clearance
  // where the patch holding it has room; `width` is the slide patch's.
  Segment slide_slit(const Slit& s, double& width) const {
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

  template <typename Half>
  void add_slide_slit(Piece& piece, const Slit& s, const Half& half, bool two_sided) const {
    double width = 0.0;
    const Segment extent = slide_slit(s, width);
    add_slit(piece, extent, s.slide_patch, width, half, two_sided);
  }

  // What a person could not cut as printed (CraftLimits): strips narrower
  // than a knife cuts cleanly, holes too small to cut, outlines that touch
  // themselves (the knife cannot follow them).
  std::vector<std::string> craft_problems(const Piece& piece) const {
    const CraftLimits& craft = options.craft;
    std::vector<std::string> out;
    const double narrowest = narrowest_strip(m.patches[piece.patch].polygon);
    if (narrowest < craft.min_strip_mm)
      out.push_back("piece " + std::to_string(piece.part) + " (" + piece.name + ") is " + fmt(narrowest) +
                    " mm wide at its narrowest, under the " + fmt(craft.min_strip_mm, 0) + " mm a knife cuts cleanly");
    for (size_t i = 0; i < piece.cut.size(); ++i) {
      const Polygon2& loop = piece.cut[i];
      const double area = std::abs(signed_area(loop));
      Vec2 at = Vec2::Zero();
      if (touches_itself(loop, at) || area < 0.5)  // a sliver loop: two cuts along one line
        out.push_back("the cut outline of piece " + std::to_string(piece.part) + " (" + piece.name +
                      ") touches itself near (" + fmt(at.x()) + ", " + fmt(at.y()) + ") mm on its sheet");
      for (size_t k = 0; k < piece.cut.size() && area >= 0.5; ++k) {
        if (k != i && contains(piece.cut[k], loop.front()) && area < craft.min_hole_mm2)
          out.push_back("piece " + std::to_string(piece.part) + " has a hole of " + fmt(area) + " mm^2, under the " +
                        fmt(craft.min_hole_mm2, 0) + " mm^2 a knife can cut");
      }
    }
    return out;
  }

  // The narrowest the paper of a polygon gets between two edges that face
  // each other (not at a corner, where two edges meet).
  static double narrowest_strip(const Polygon2& polygon) {
    const size_t n = polygon.size();
    double narrowest = 1e300;
    for (size_t i = 0; i < n; ++i)
      for (size_t k = i + 2; k < n; ++k) {
        if (i == 0 && k == n - 1) continue;  // neighbours across the closing vertex
        const Vec2 &a = polygon[i], &b = polygon[(i + 1) % n], &c = polygon[k], &d = polygon[(k + 1) % n];
        if ((b - a).normalized().dot((d - c).normalized()) > -0.9) continue;  // not facing each other
        narrowest = std::min({narrowest, distance_to_segment(a, c, d), distance_to_segment(b, c, d),
                              distance_to_segment(c, a, b), distance_to_segment(d, a, b)});
      }
    // A convex polygon's width (two sides nearly parallel or a vertex over a side).
    for (size_t i = 0; i < n; ++i) {
      const Line2 side{polygon[i], (polygon[(i + 1) % n] - polygon[i]).normalized()};
      double reach = 0.0;
      bool convex_side = true;
      for (const Vec2& v : polygon) {
        const double d = side.signed_distance(v);
        convex_side = convex_side && d > -1e-6;
        reach = std::max(reach, d);
      }
      if (convex_side) narrowest = std::min(narrowest, reach);
    }
    return narrowest;
  }

  static bool touches_itself(const Polygon2& loop, Vec2& at) {
    const size_t n = loop.size();
    at = loop.empty() ? Vec2::Zero() : loop.front();
    for (size_t i = 0; i < n; ++i)
      for (size_t k = 0; k < n; ++k) {
        if (k == i || (k + 1) % n == i) continue;  // the vertex's own edges
        if (distance_to_segment(loop[i], loop[k], loop[(k + 1) % n]) < 0.05) {
          at = loop[i];
          return true;
        }
      }
    return false;
  }

  static bool self_overlaps(const Piece& piece) {
    const std::vector<Polygon2> parts = paper_of(piece);
    for (size_t i = 0; i < parts.size(); ++i)
      for (size_t k = i + 1; k < parts.size(); ++k)
        if (overlap_area(parts[i], parts[k]) > kOverlapMm2) return true;
    return false;
  }

  // The outline to cut: every edge of the paper less the lines where its
  // parts meet (folds and flap edges).
  static void cut_outline(Piece& piece) {
    std::vector<Segment> inner;
    for (const FoldLine& f : piece.folds) inner.push_back(f.line);
    for (const Segment& s : piece.flap_edges) inner.push_back(s);
    std::vector<Segment> pieces;
    for (const Polygon2& part : paper_of(piece)) {
      for (size_t i = 0; i < part.size(); ++i) {
        const Segment e{part[i], part[(i + 1) % part.size()]};
        const double len = e.length();
        std::vector<std::pair<double, double>> covered;
        for (const Segment& s : inner) {
          double t0 = 0, t1 = 0;
          if (collinear_overlap(e, s.a, s.b, t0, t1)) covered.push_back({t0, t1});
        }
        std::sort(covered.begin(), covered.end());
        double at = 0.0;
        const Vec2 u = (e.b - e.a) / len;
        for (const auto& [t0, t1] : covered) {
          if (t0 > at + kTolerance) pieces.push_back({e.a + at * u, e.a + t0 * u});
          at = std::max(at, t1);
        }
        if (at < len - kTolerance) pieces.push_back({e.a + at * u, e.b});
      }
    }
    // Chain the segments into closed loops.
    std::vector<bool> used(pieces.size(), false);
    for (size_t start = 0; start < pieces.size(); ++start) {
      if (used[start]) continue;
      used[start] = true;
      Polygon2 loop{pieces[start].a, pieces[start].b};
      for (bool extended = true; extended;) {
        extended = false;
        for (size_t k = 0; k < pieces.size(); ++k) {
          if (used[k]) continue;
          const Vec2& end = loop.back();
          if ((pieces[k].a - end).norm() < 1e-6) {
            loop.push_back(pieces[k].b);
          } else if ((pieces[k].b - end).norm() < 1e-6) {
            loop.push_back(pieces[k].a);
          } else {
            continue;
          }
          used[k] = true;
          extended = true;
        }
      }
      if ((loop.front() - loop.back()).norm() < 1e-6) loop.pop_back();
      piece.cut.push_back(loop);
    }
  }

  // Turns the piece to its smallest bounding box that fits (landscape
  // preferred, for shelves), puts its caption above, and moves its box's
  // corner to the origin.
  void orient(Piece& piece, double width, double height) const {
    const std::vector<Vec2> points = points_of(piece);
    double best_area = 1e300, best_angle = 0.0;
    bool fits = false;
    auto consider = [&](double a) {
      const Affine2 r = rotation(a);
      std::vector<Vec2> turned;
      for (const Vec2& v : points) turned.push_back(r(v));
      const Vec2 size = box_of(turned).sizes();
      const double w = std::max(size.x(), caption_width(piece)), h = size.y() + kCaptionMm + 1.5;
      const bool ok = w <= width - 1e-6 && h <= height - 1e-6;  // with room for rounding
      const double area = w * h * (size.x() >= size.y() ? 1.0 : 1.02);  // landscape breaks ties
      if ((ok && !fits) || (ok == fits && area < best_area - 1e-9)) {
        fits = ok;
        best_area = area;
        best_angle = a;
      }
    };
    // The best box has a side along some direction between two points of the piece.
    for (size_t i = 0; i < points.size(); ++i)
      for (size_t k = i + 1; k < points.size(); ++k) {
        const Vec2 d = points[k] - points[i];
        if (d.norm() < 1.0) continue;
        const double a = -std::atan2(d.y(), d.x());
        consider(a);
        consider(a + 0.5 * kPi);
      }
    consider(0.0);
    consider(0.5 * kPi);
    transform(piece, rotation(best_angle));
    settle(piece);
    if (!fits) {
      const Vec2 size = piece.bounds.sizes();
      throw Error("blueprint: piece " + std::to_string(piece.part) + " (" + piece.name +
                  (piece.faces.size() > 1 ? ", front and reverse side by side" : "") + ") needs " +
                  fmt(std::min(size.x(), size.y())) + " x " + fmt(std::max(size.x(), size.y())) + " mm, more than the " +
                  fmt(width) + " x " + fmt(height) + " mm printable on " + to_string(options.paper) +
                  " paper inside the margins: choose larger paper (or smaller margins), or scale the design down");
    }
  }

  // The piece of a patch; its front and reverse as two pieces when even apart
  // they fit no sheet together.
  std::vector<Piece> make_pieces(int patch, double width, double height) const {
    const Patch& p = m.patches[patch];
    if (p.role == PatchRole::Ground) {
      Piece piece = build_piece(patch, kSingle);
      cut_outline(piece);
      orient(piece, width, height);
      return {piece};
    }
    if (options.duplex) {
      Piece piece = build_piece(patch, kDuplex);
      if (self_overlaps(piece))
        throw Error("blueprint: the glue tabs of " + piece_name(patch) + " overlap each other or its face");
      cut_outline(piece);
      orient(piece, width, height);
      return {piece};
    }
    // The fold edge: a free edge with the whole patch on one side of it, so
    // the mirrored reverse lies clear; the most compact valid piece wins.
    const std::vector<Segment> busy = busy_segments(patch);
    const size_t n = p.polygon.size();
    Piece best;
    double best_area = 1e300;
    for (size_t i = 0; i < n; ++i) {
      const Segment e{p.polygon[i], p.polygon[(i + 1) % n]};
      if (e.length() < 2.0 || side_of(p.polygon, e.a, e.b) == 0) continue;
      bool free = true;
      for (const Segment& s : busy) {
        double t0 = 0, t1 = 0;
        free = free && !collinear_overlap(e, s.a, s.b, t0, t1);
      }
      if (!free) continue;
      Piece piece = build_piece(patch, static_cast<int>(i));
      if (self_overlaps(piece)) continue;
      cut_outline(piece);
      try {
        orient(piece, width, height);
      } catch (const Error&) {
        continue;
      }
      const double area = piece.bounds.volume() - 1e-3 * e.length();
      if (area < best_area) {
        best_area = area;
        best = piece;
      }
    }
    if (!best.faces.empty()) return {best};
    Piece piece = build_piece(patch, kApart);
    if (self_overlaps(piece))
      throw Error("blueprint: the glue tabs of " + piece_name(patch) + " overlap each other or its faces");
    cut_outline(piece);
    try {
      orient(piece, width, height);
      return {piece};
    } catch (const Error&) {
    }
    std::vector<Piece> halves = split(piece);
    for (Piece& half : halves) {
      cut_outline(half);
      orient(half, width, height);  // throws with the sizes when even one face does not fit
    }
    return halves;
  }

  // A piece printed apart as two: its front with what hangs on it, and its reverse.
  static std::vector<Piece> split(const Piece& piece) {
    auto on_edge = [](const Polygon2& outline, const Segment& s) {
      for (size_t k = 0; k < outline.size(); ++k) {
        double t0 = 0, t1 = 0;
        if (collinear_overlap(s, outline[k], outline[(k + 1) % outline.size()], t0, t1)) return true;
      }
      return false;
    };
    std::vector<Piece> halves(2);
    for (int h = 0; h < 2; ++h) {
      Piece& half = halves[h];
      const Polygon2& outline = piece.faces[h].outline;
      half.part = piece.part;
      half.patch = piece.patch;
      half.name = piece.name + (h ? " back" : " front");
      half.faces = {piece.faces[h]};
      for (const GlueTab& t : piece.tabs)
        if (on_edge(outline, t.base)) half.tabs.push_back(t);
      for (const FoldLine& f : piece.folds)
        if (on_edge(outline, f.line)) half.folds.push_back(f);
      for (const Segment& e : piece.flap_edges)
        if (on_edge(outline, e)) half.flap_edges.push_back(e);
      for (const GlueMark& g : piece.marks)
        if (overlap_area(g.outline, outline) > kOverlapMm2) half.marks.push_back(g);
      for (const SlitCut& c : piece.slits)
        if (contains(outline, 0.5 * (c.line.a + c.line.b))) half.slits.push_back(c);
      for (const Vec2& v : piece.registration)
        if (contains(outline, v)) half.registration.push_back(v);
    }
    return halves;
  }
};

// Packing by the pieces' shapes, not their boxes: each sheet is a grid of
// 1 mm cells, a piece marks every cell within half the gap (plus the cell's
// half diagonal) of its paper or caption, and goes where its marks meet
// none already taken, at any quarter turn, nearest the sheet's top-left
// corner. Two pieces whose marks do not meet are at least the gap apart:
// a point halfway between two closer points would lie in a cell both mark.
constexpr double kCellMm = 1.0;
constexpr int kMaxCells = 320;  // columns of a sheet grid (paper width plus padding)
using CellRow = std::bitset<kMaxCells>;

struct Footprint {
  Vec2 size = Vec2::Zero();   // the piece's box, mm
  int width = 0, height = 0;  // the same in whole cells
  std::vector<CellRow> rows;  // height + 2 pad rows, width + 2 pad columns, box corner at (pad, pad)
};

// The caption above a piece, as a box of paper for the packing.
Polygon2 caption_box(const Piece& piece) {
  const Vec2 at = piece.caption_at;
  const double w = caption_width(piece);
  return {at + Vec2(0, -kCaptionMm), at + Vec2(w, -kCaptionMm), at + Vec2(w, 1.0), at + Vec2(0, 1.0)};
}

Footprint footprint(const Piece& piece, double reach, int pad) {
  Footprint f;
  const Vec2 size = piece.bounds.sizes();
  f.size = size;
  f.width = static_cast<int>(std::ceil(size.x() / kCellMm - 1e-9));
  f.height = static_cast<int>(std::ceil(size.y() / kCellMm - 1e-9));
  f.rows.assign(f.height + 2 * pad, CellRow());
  std::vector<Polygon2> parts = paper_of(piece);
  parts.push_back(caption_box(piece));
  const Vec2 origin = piece.bounds.min();
  for (const Polygon2& part : parts) {
    Eigen::AlignedBox2d box;
    for (const Vec2& v : part) box.extend(v - origin);
    const int x0 = std::max(0, static_cast<int>(std::floor((box.min().x() - reach) / kCellMm)) + pad);
    const int x1 = std::min(f.width + 2 * pad - 1, static_cast<int>(std::ceil((box.max().x() + reach) / kCellMm)) + pad);
    const int y0 = std::max(0, static_cast<int>(std::floor((box.min().y() - reach) / kCellMm)) + pad);
    const int y1 = std::min(f.height + 2 * pad - 1, static_cast<int>(std::ceil((box.max().y() + reach) / kCellMm)) + pad);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        if (f.rows[y][x]) continue;
        const Vec2 centre = origin + kCellMm * Vec2(x - pad + 0.5, y - pad + 0.5);
        if (contains(part, centre) || distance_to_boundary(part, centre) < reach) f.rows[y].set(x);
      }
  }
  return f;
}

struct SheetGrid {
  Vec2 size = Vec2::Zero();   // the printable area, mm
  int width = 0, height = 0, pad = 0;
  std::vector<CellRow> rows;
  SheetGrid(const Vec2& mm, int p)
      : size(mm), width(static_cast<int>(std::ceil(mm.x() / kCellMm))), height(static_cast<int>(std::ceil(mm.y() / kCellMm))),
        pad(p), rows(height + 2 * p + 1) {}

  bool free_at(const Footprint& f, int x, int y) const {
    for (size_t r = 0; r < f.rows.size(); ++r)
      if ((rows[y + r] & (f.rows[r] << x)).any()) return false;
    return true;
  }
  // The free place nearest the top-left corner (rows first), or false.
  bool find(const Footprint& f, int& at_x, int& at_y) const {
    // The piece's box inside the printable area (mm; its last cell may stick out of the grid's last).
    for (int y = 0; y * kCellMm + f.size.y() <= size.y() - 1e-7; ++y)
      for (int x = 0; x * kCellMm + f.size.x() <= size.x() - 1e-7; ++x)
        if (free_at(f, x, y)) {
          at_x = x, at_y = y;
          return true;
        }
    return false;
  }
  void take(const Footprint& f, int x, int y) {
    for (size_t r = 0; r < f.rows.size(); ++r) rows[y + r] |= f.rows[r] << x;
  }
};

std::vector<BlueprintPage> pack(std::vector<Piece> pieces, const Eigen::AlignedBox2d& area, double gap) {
  const double reach = 0.5 * gap + 0.5 * std::sqrt(2.0) * kCellMm;
  const int pad = static_cast<int>(std::ceil(reach / kCellMm)) + 1;
  if (std::ceil(area.sizes().x() / kCellMm) + 2 * pad + 1 > kMaxCells)
    throw Error("blueprint: the paper is too wide to pack");
  std::stable_sort(pieces.begin(), pieces.end(),
                   [](const Piece& a, const Piece& b) { return a.bounds.volume() > b.bounds.volume() + 1e-9; });
  std::vector<BlueprintPage> pages;
  std::vector<SheetGrid> grids;
  for (const Piece& piece : pieces) {
    // The piece as oriented (its smallest box), and turned by each further quarter.
    std::vector<Piece> turns{piece};
    for (int k = 1; k < 4; ++k) {
      Piece turned = turns.back();
      transform(turned, rotation(0.5 * kPi));
      settle(turned);
      turns.push_back(turned);
    }
    std::vector<Footprint> prints;
    for (const Piece& t : turns) prints.push_back(footprint(t, reach, pad));
    bool placed = false;
    for (size_t page = 0; page <= grids.size() && !placed; ++page) {
      if (page == grids.size()) {
        grids.emplace_back(area.sizes(), pad);
        pages.emplace_back();
      }
      int best = -1, best_x = 0, best_y = 0;
      for (size_t k = 0; k < turns.size(); ++k) {
        int x = 0, y = 0;
        if (!grids[page].find(prints[k], x, y)) continue;
        if (best < 0 || std::make_pair(y, x) < std::make_pair(best_y, best_x)) best = static_cast<int>(k), best_x = x, best_y = y;
      }
      if (best < 0) {
        if (page + 1 == grids.size() && pages[page].pieces.empty())
          throw Error("blueprint: piece " + std::to_string(piece.part) + " does not fit an empty sheet");
        continue;
      }
      grids[page].take(prints[best], best_x, best_y);
      Piece fitted = turns[best];
      const Vec2 at = area.min() + kCellMm * Vec2(best_x, best_y) - fitted.bounds.min();
      transform(fitted, translation(at));
      fitted.bounds = Eigen::AlignedBox2d(fitted.bounds.min() + at, fitted.bounds.max() + at);
      pages[page].pieces.push_back(fitted);
      placed = true;
    }
  }
  for (BlueprintPage& page : pages)
    std::sort(page.pieces.begin(), page.pieces.end(), [](const Piece& a, const Piece& b) { return a.part < b.part; });
  return pages;
}

std::vector<std::string> wrap(const std::string& text, size_t width, const std::string& indent) {
  std::vector<std::string> lines;
  std::istringstream words(text);
  std::string word, line;
  while (words >> word) {
    if (!line.empty() && line.size() + 1 + word.size() > width) {
      lines.push_back(line);
      line = indent;
    }
    line += (line.empty() || line == indent ? "" : " ") + word;
  }
  if (!line.empty()) lines.push_back(line);
  return lines;
}

const char* face_name(int face) { return face > 0 ? "front" : "back"; }

// The design's painted textures (paths relative to `directory`) onto the
// piece's faces, and onto its tabs those of the faces they cover.
void attach_textures(Piece& piece, const nlohmann::json& textures, const std::string& directory) {
  for (const nlohmann::json& t : textures) {
    if (t["patch"].is_null()) continue;  // the page
    const int patch = t["patch"].get<int>();
    const int face = t["face"].get<std::string>() == "front" ? 1 : -1;
    std::filesystem::path path = t["path"].get<std::string>();
    if (path.is_relative() && !directory.empty()) path = std::filesystem::path(directory) / path;
    const Vec2 origin(t["origin"][0].get<double>(), t["origin"][1].get<double>());
    const Vec2 size(t["size"][0].get<double>(), t["size"][1].get<double>());
    for (std::vector<PieceFace>* faces : {&piece.faces, &piece.back_side})
      for (PieceFace& f : *faces)
        if (patch == piece.patch && f.face == face) f.texture = path.string(), f.texture_origin = origin, f.texture_size = size;
    for (GlueTab& tab : piece.tabs)
      if (tab.covers_face && patch == tab.destination_patch && face == tab.destination_face)
        tab.texture = path.string(), tab.texture_origin = origin, tab.texture_size = size;
  }
}

}  // namespace

namespace {

// How far below its ground the design swings (mm, 0 when nothing does), and
// the patch that goes deepest. Checked whatever the design's options say:
// an edited design may no longer keep above its page.
double depth_below_ground(const Design& design, int& deepest) {
  deepest = -1;
  const Mechanism& m = design.mechanism;
  CollisionOptions check;
  check.ground_collision = true;
  check.require_step_bound = false;
  bool below = false;
  for (const Collision& c : find_collisions(m, check).collisions) below = below || c.patches[1] < 0;
  if (!below) return 0.0;
  double depth = 0.0;
  for (const std::vector<Pose>& sample : opening_poses(design))
    for (const Patch& p : m.patches)
      for (const Vec2& v : p.polygon) {
        const double z = (sample[p.id] * lift(v)).z();
        if (-z > depth) depth = -z, deepest = p.id;
      }
  return depth;
}

// The patches joined to each patch: hinged to it, glued onto it or it onto them.
std::vector<std::vector<int>> neighbours(const Mechanism& m) {
  std::vector<std::vector<int>> out(m.patches.size());
  auto join = [&](int a, int b) {
    out[a].push_back(b);
    out[b].push_back(a);
  };
  for (const Hinge& h : m.hinges) join(h.patches[0], h.patches[1]);
  for (const Patch& p : m.patches)
    if (p.glued_to >= 0) join(p.id, p.glued_to);
  return out;
}

// Pairs (inner, outer) of patches glued onto one face of one host where they
// overlap: the inner lies nearer the host (in the flat layout's stacking,
// which the painted faces follow), so it goes on first.
std::vector<std::pair<int, int>> stacked_glue(const Mechanism& m) {
  const FlatLayout flat = flat_layout(m, FlatState::Untransformed);
  // A point where both lie on their host, if they overlap there.
  auto overlap_point = [&](const Patch& a, const Patch& b, Vec2& point) {
    for (const Polygon2& ab : intersection(a.polygon, b.polygon))
      for (const Polygon2& shared : intersection(ab, m.patches[a.glued_to].polygon)) {
        if (std::abs(signed_area(shared)) < 0.5) continue;
        const std::array<int, 3> t = triangulate(shared).front();
        point = (shared[t[0]] + shared[t[1]] + shared[t[2]]) / 3.0;
        return true;
      }
    return false;
  };
  std::vector<std::pair<int, int>> out;
  for (const Patch& a : m.patches)
    for (const Patch& b : m.patches) {
      if (a.id >= b.id || a.glued_to < 0 || a.glued_to != b.glued_to || a.glued_side != b.glued_side) continue;
      Vec2 point;
      if (!overlap_point(a, b, point)) continue;
      const std::vector<int> layers = flat.layers_at(point);
      auto depth = [&](int id) {  // layers between it and the host
        const auto at = std::find(layers.begin(), layers.end(), id);
        const auto host_at = std::find(layers.begin(), layers.end(), a.glued_to);
        return at == layers.end() || host_at == layers.end() ? 0L : std::abs(at - host_at);
      };
      if (depth(a.id) <= depth(b.id)) out.push_back({a.id, b.id});
      else out.push_back({b.id, a.id});
    }
  return out;
}

// The building order: the ground, then each time the first patch by
// priority (those in `early` first, then the design's order) that joins one
// already on, once what it is glued over is on and, for one in `late`,
// once every early one is.
std::vector<int> building_order(const Mechanism& m, const std::vector<bool>& early, const std::vector<bool>& late) {
  const std::vector<std::vector<int>> joined = neighbours(m);
  const std::vector<std::pair<int, int>> stacked = stacked_glue(m);
  const size_t n = m.patches.size();
  std::vector<bool> placed(n, false);
  std::vector<int> order;
  for (const Patch& p : m.patches)
    if (p.role == PatchRole::Ground) order.push_back(p.id), placed[p.id] = true;
  while (order.size() < n) {
    bool early_left = false;
    for (size_t i = 0; i < n; ++i) early_left = early_left || (early[i] && !placed[i]);
    int best = -1;
    for (int pass = 0; pass < 2 && best < 0; ++pass)  // the second pass: no joined one left (a loose part)
      for (size_t i = 0; i < n; ++i) {
        if (placed[i] || (late[i] && early_left && pass == 0)) continue;
        bool ready = pass == 1;
        for (int k : joined[i]) ready = ready || placed[k];
        for (const auto& [inner, outer] : stacked) ready = ready && !(outer == static_cast<int>(i) && !placed[inner]);
        if (!ready) continue;
        if (best < 0 || (early[i] && !early[best])) best = static_cast<int>(i);
      }
    if (best < 0)  // only a cycle of stacking rules is left: take the design's order
      for (size_t i = 0; i < n && best < 0; ++i)
        if (!placed[i]) best = static_cast<int>(i);
    order.push_back(best);
    placed[best] = true;
  }
  return order;
}

// The assembly steps, in building order (parts are numbered in it): each
// piece joined to those already on; the ground onto the book page once
// everything glued under it is on (never, for a free-standing build).
void write_steps(Blueprint& bp, const Layouter& layouter, const std::vector<int>& order, int ground, double below,
                 int deepest) {
  const Mechanism& m = layouter.m;
  auto part = [&](int patch) { return layouter.part_of[patch]; };
  auto piece = [](int n) { return "piece " + std::to_string(n); };
  auto made_at = [&](const Joint& j) { return std::max(part(j.carrier), part(j.destination)); };
  int page_after = 1;  // the ground goes onto the page after this part's step
  std::vector<int> under;
  for (const Joint& j : layouter.joints)
    if (j.destination == ground && j.mark_face < 0) {
      page_after = std::max(page_after, made_at(j));
      under.push_back(part(j.carrier));
    }
  std::sort(under.begin(), under.end());
  under.erase(std::unique(under.begin(), under.end()), under.end());

  std::vector<std::string> text;
  auto line = [&](const std::string& s) {
    const std::vector<std::string> lines = wrap(s, kLineChars, "    ");
    text.insert(text.end(), lines.begin(), lines.end());
  };
  line("Print at 100% (no 'fit to page'): the scale bar on every sheet must measure 50 mm.");
  line("Cut every piece out along the solid black lines, and cut the slits (short black lines inside pieces).");
  if (bp.duplex)
    line("Print double-sided, flipping on the long edge: held to the light, the crosses in the corners of each sheet "
         "meet. Every piece is one layer, printed on both sides. Crease every glue tab along its blue dashed valley line.");
  else
    line("Two-sided pieces: fold along the red dash-dot mountain line, blank sides together, and glue the two halves "
         "back to back. Then crease every glue tab along its blue dashed valley line.");
  std::string apart;
  for (const BlueprintPage& page : bp.pages)
    for (const Piece& printed : page.pieces)
      if (!printed.registration.empty() && apart.find(" " + std::to_string(printed.part) + ",") == std::string::npos)
        apart += " " + std::to_string(printed.part) + ",";
  if (!apart.empty()) {
    apart.pop_back();
    line("Pieces printed with their reverse apart (" + apart.substr(1) + "): cut out both halves, pierce the two small "
         "crosses on each with a pin, and glue the halves blank side to blank side with the pin holes on each other.");
  }
  line("A tab labelled A1 (\"onto 3\") is glued onto the grey area labelled A1 on piece 3. Glue on the tab's blank "
       "side, and keep glue off the slits. Do the steps in their order.");
  text.push_back("");

  Eigen::AlignedBox2d ground_box;
  for (const Vec2& v : bp.ground_on_page) ground_box.extend(v);
  const std::string onto_page = "glue piece 1 onto the book page (" + fmt(bp.book_width_mm, 0) + " x " +
                                fmt(bp.book_height_mm, 0) + " mm) as the diagram shows, its box " +
                                fmt(ground_box.min().x() + 0.5 * bp.book_width_mm) + " mm from the page's left edge and " +
                                fmt(ground_box.min().y() + 0.5 * bp.book_height_mm) +
                                " mm from its bottom edge, the page lying open and flat";
  std::vector<const Joint*> made;  // so far, to say what lies over what
  auto add = [&](AssemblyStep step, const std::string& what) {
    step.text = std::to_string(bp.steps.size() + 1) + ". " + what;
    line(step.text);
    bp.steps.push_back(step);
  };
  for (size_t i = 0; i < order.size(); ++i) {
    const int n = static_cast<int>(i) + 1;
    AssemblyStep step;
    step.part = n;
    if (n == 1) {
      if (bp.free_standing) {
        add(step, "Piece 1 is the ground. This pop-up stands free: as it moves, " + piece(part(deepest)) +
                      " swings " + fmt(below, 0) + " mm below piece 1, so do not glue piece 1 onto a book page or a "
                      "card. Build it in your hands, and show it held by the edges of piece 1 or laid across two "
                      "books with the space under it clear.");
      } else if (page_after == 1) {
        step.ground_onto_page = true;
        add(step, "Piece 1 is the ground: " + onto_page + ".");
      } else {
        add(step, "Piece 1 is the ground: keep it loose for now; pieces glued under it go on first.");
      }
      continue;
    }
    std::vector<std::string> actions;
    for (const Joint& j : layouter.joints) {
      if (made_at(j) != n) continue;
      const int cp = part(j.carrier), dp = part(j.destination);
      std::string where = std::string("the ") + face_name(j.mark_face) + " of " + piece(dp) + " at " + j.label;
      if (dp == 1 && j.mark_face < 0 && !bp.free_standing) where += " (piece 1 is not on the book page yet)";
      std::string s;
      switch (j.kind) {
        case Joint::HingeTab:
          s = "glue tab " + j.label + " of " + piece(cp) + " onto " + where + " (a hinge: leave the crease free)";
          break;
        case Joint::GlueArea:
          s = "glue the " + std::string(face_name(j.carrier_face)) + " area " + j.label + " of " + piece(cp) +
              " flat onto " + where;
          break;
        case Joint::FlatTab:
          s = "glue the flat tab " + j.label + " of " + piece(cp) + " onto " + where + ", edges meeting on the hinge line";
          break;
        case Joint::SlitTab:
          s = "push the tab " + j.label + " of " + piece(cp) + " through the slit in " + piece(dp) +
              " and glue it onto " + where;
          break;
      }
      // Where glue areas stack, the later lies on top.
      for (const Joint* k : made)
        if (k->destination == j.destination && k->mark_face == j.mark_face && overlap_area(j.mark, k->mark) > 1.0)
          s += ", over " + piece(part(k->carrier)) + " where " + j.label +
               " and " + k->label + " overlap";
      made.push_back(&j);
      step.joints.push_back(j.label);
      actions.push_back(s);
    }
    for (int id : layouter.taped) {
      const Hinge& h = m.hinges[id];
      const int pa = part(h.patches[0]), pb = part(h.patches[1]);
      if (std::max(pa, pb) != n) continue;
      actions.push_back("tape " + piece(std::min(pa, pb)) + " and " + piece(std::max(pa, pb)) +
                        " together along their hinge (" + fmt((h.line[1] - h.line[0]).norm()) +
                        " mm, no room for a glue tab): tape on both faces, the edges just apart");
    }
    for (const auto& [patch, host] : layouter.butted) {
      const int pa = part(patch), pb = part(host);
      if (std::max(pa, pb) != n) continue;
      actions.push_back(pb == 1 ? "glue " + piece(pa) + " flat onto the book page, its edge against the edge of piece 1"
                                : "tape " + piece(pa) + " to " + piece(pb) + " edge to edge, flat (no room for a glue tab)");
    }
    for (const Slit& slit : m.slits) {
      const int slide = part(slit.slide_patch), holder = part(slit.patch);
      if (std::max(slide, holder) != n) continue;
      step.threaded.push_back(slide);
      actions.push_back("thread the free end of " + piece(slide) + " through its slit in " + piece(holder));
    }
    std::string s = "Piece " + std::to_string(n) + " (" + layouter.patch_name(order[i]) + "):";
    for (size_t k = 0; k < actions.size(); ++k) s += (k ? "; " : " ") + actions[k];
    add(step, s + (actions.empty() ? " it is joined by the next pieces." : "."));
    if (n == page_after && n > 1 && !bp.free_standing) {
      AssemblyStep page;
      page.ground_onto_page = true;
      std::string with;
      for (size_t k = 0; k < under.size(); ++k)
        with += (k ? (k + 1 == under.size() ? " and " : ", ") : "") + std::to_string(under[k]);
      std::string u = onto_page;
      u[0] = 'G';
      add(page, u + ", with " + (under.size() > 1 ? "pieces " : "piece ") + with + " glued under it lying flat too.");
    }
  }
  std::string tab_parts;
  for (size_t i = 0; i < order.size(); ++i)
    if (m.patches[order[i]].role == PatchRole::Tab) tab_parts += (tab_parts.empty() ? "" : ", ") + std::to_string(i + 1);
  if (!tab_parts.empty())
    line("The pull-tab is pieces " + tab_parts + ": with the book open, push and pull its handle to transform the pop-up.");
  bp.assembly_pages = {text};
}

// Splits the assembly lines into printed pages (the first also holds the
// book-page diagram), closing the line spacing and shrinking the diagram a
// little rather than leave a last page of a few lines.
void paginate(Blueprint& bp, double height) {
  const std::vector<std::string> text = bp.assembly_pages.front();
  bp.assembly_pages.clear();
  if (bp.free_standing) bp.assembly_diagram_mm = 0.0;
  const double text_height = height - bp.assembly_title_mm;
  auto pages_at = [&](double line_mm) {
    const size_t first = static_cast<size_t>(std::max(1.0, (text_height - bp.assembly_diagram_mm) / line_mm));
    const size_t later = static_cast<size_t>(std::max(1.0, text_height / line_mm));
    return text.size() <= first ? 1 : 1 + (text.size() - first + later - 1) / later;
  };
  // The first of these that needs the fewest pages: closer lines, then a smaller diagram.
  const double diagram = bp.assembly_diagram_mm;
  std::vector<std::pair<double, double>> layouts{{bp.assembly_line_mm, diagram}, {4.0, diagram}};
  if (diagram > 0) layouts.insert(layouts.end(), {{4.0, 0.75 * diagram}, {4.0, 0.6 * diagram}});
  size_t fewest = SIZE_MAX;
  std::pair<double, double> chosen = layouts.front();
  for (const auto& [line_mm, diagram_mm] : layouts) {
    bp.assembly_diagram_mm = diagram_mm;
    const size_t pages = pages_at(line_mm);
    if (pages < fewest) fewest = pages, chosen = {line_mm, diagram_mm};
  }
  bp.assembly_line_mm = chosen.first;
  bp.assembly_diagram_mm = chosen.second;
  const size_t first_lines =
      static_cast<size_t>(std::max(1.0, (text_height - bp.assembly_diagram_mm) / bp.assembly_line_mm));
  const size_t later_lines = static_cast<size_t>(std::max(1.0, text_height / bp.assembly_line_mm));
  for (size_t at = 0; at < text.size();) {
    const size_t take = std::min(text.size() - at, bp.assembly_pages.empty() ? first_lines : later_lines);
    bp.assembly_pages.emplace_back(text.begin() + static_cast<long>(at), text.begin() + static_cast<long>(at + take));
    at += take;
  }
}

}  // namespace

Blueprint layout_blueprint(const Design& design, const BlueprintOptions& options) {
  options.validate();
  const Mechanism& m = design.mechanism;
  if (m.patches.empty()) throw Error("blueprint: the design has no patches");
  Blueprint bp;
  bp.paper = options.paper;
  bp.width_mm = options.paper == Paper::A4 ? 210.0 : 215.9;
  bp.height_mm = options.paper == Paper::A4 ? 297.0 : 279.4;
  bp.margin_mm = options.margin_mm;
  bp.footer_mm = options.footer_mm;
  bp.dpi = options.dpi;
  bp.min_text_mm = options.craft.min_text_mm;
  bp.duplex = options.duplex;
  bp.book_width_mm = design.page_width_mm;
  bp.book_height_mm = design.page_height_mm;
  const Eigen::AlignedBox2d area = bp.printable();
  const double width = area.sizes().x(), height = area.sizes().y();
  if (width < 50 || height < 50) throw Error("blueprint: the margins leave no room on the paper");
  int ground = 0, deepest = -1;
  for (const Patch& p : m.patches)
    if (p.role == PatchRole::Ground) ground = p.id;
  const double below = depth_below_ground(design, deepest);
  bp.free_standing = below > 0.0;

  Layouter layouter(design, options);
  auto number = [&](const std::vector<int>& order) {
    layouter.part_of.assign(m.patches.size(), 0);
    for (size_t i = 0; i < order.size(); ++i) layouter.part_of[order[i]] = static_cast<int>(i) + 1;
    layouter.make_joints();
  };
  auto under_ground = [&](const Joint& j) { return j.destination == ground && j.mark_face < 0; };
  // Numbered once in the design's order to see which patches are glued under
  // the ground (on before the ground goes onto the page), then for good.
  std::vector<int> order(m.patches.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  number(order);
  std::vector<bool> early(m.patches.size(), false), late(m.patches.size(), false);
  for (const Joint& j : layouter.joints)
    if (under_ground(j)) early[j.carrier] = true;
  for (const auto& [patch, host] : layouter.butted)
    if (host == ground) late[patch] = true;  // laid on the book page beside the ground
  order = building_order(m, early, late);
  number(order);
  std::stable_sort(layouter.joints.begin(), layouter.joints.end(), [&](const Joint& a, const Joint& b) {
    return std::max(layouter.part_of[a.carrier], layouter.part_of[a.destination]) <
           std::max(layouter.part_of[b.carrier], layouter.part_of[b.destination]);
  });
  for (size_t i = 0; i < layouter.joints.size(); ++i) layouter.joints[i].label = "A" + std::to_string(i + 1);

  std::vector<Piece> pieces;
  for (int patch : order)
    for (Piece& piece : layouter.make_pieces(patch, width, height)) {
      attach_textures(piece, design.textures, options.texture_directory);
      pieces.push_back(piece);
    }
  bp.pages = pack(pieces, area, options.gap_mm);
  for (size_t sheet = 0; sheet < bp.pages.size(); ++sheet)
    for (const Piece& piece : bp.pages[sheet].pieces)
      for (std::string& problem : layouter.craft_problems(piece))
        bp.craft_problems.push_back({piece.part, problem + " (sheet " + std::to_string(sheet + 1) + ")"});
  bp.ground_on_page = m.patches[ground].polygon;
  bp.taped_hinges = layouter.taped;
  write_steps(bp, layouter, order, ground, below, deepest);
  paginate(bp, height);
  return bp;
}

}  // namespace popup
