#include "popup/refinement.h"

#include <clipper.hpp>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <list>
#include <set>

#include "model/exact_polygons.h"
#include "popup/design_check.h"
#include "popup/error.h"
#include "popup/flat_state.h"
#include "popup/invariants.h"
#include "popup/motion.h"
#include "popup/patch_outline.h"

namespace popup {

namespace {

using exact::Region;

// The rectangle within `half_width` of the segment [a, b].
Polygon2 strip(const Vec2& a, const Vec2& b, double half_width) {
  const Vec2 n = Vec2(-(b - a).y(), (b - a).x()).normalized() * half_width;
  return {a - n, b - n, b + n, a + n};
}

void join(Region& region, const Polygon2& polygon) {
  if (const std::optional<exact::Polygon> p = exact::from(polygon)) region.join(*p);
}

// A region's pieces as plain polygons: outer boundaries counter-clockwise,
// holes clockwise.
std::vector<Polygon2> to_polygons(const Region& region) {
  std::list<exact::PolygonWithHoles> parts;
  region.polygons_with_holes(std::back_inserter(parts));
  std::vector<Polygon2> out;
  for (const exact::PolygonWithHoles& part : parts) {
    out.push_back(exact::to_doubles(part.outer_boundary()));
    for (auto h = part.holes_begin(); h != part.holes_end(); ++h) {
      Polygon2 hole = exact::to_doubles(*h);
      if (signed_area(hole) > 0) std::reverse(hole.begin(), hole.end());
      out.push_back(std::move(hole));
    }
  }
  return out;
}

// A page point of a patch in a flat state and back: flat poses are
// rotations about z, or mirrors for the flipped patches.
struct FlatMap {
  Eigen::Matrix2d linear;
  Vec2 offset;
  explicit FlatMap(const Pose& pose) : linear(pose.linear().topLeftCorner<2, 2>()), offset(pose.translation().head<2>()) {}
  Vec2 to_frame(const Vec2& page) const { return linear.transpose() * (page - offset); }
  Vec2 to_page(const Vec2& frame) const { return linear * frame + offset; }
};

// The half of `box` where a + b x + c y > 0.
Polygon2 half_plane(const Eigen::Vector4d& box, double a, double b, double c) {
  const Polygon2 corners = {{box[0], box[1]}, {box[2], box[1]}, {box[2], box[3]}, {box[0], box[3]}};
  auto value = [&](const Vec2& p) { return a + b * p.x() + c * p.y(); };
  Polygon2 out;
  for (size_t i = 0; i < corners.size(); ++i) {
    const Vec2& p = corners[i];
    const Vec2& q = corners[(i + 1) % corners.size()];
    const double vp = value(p), vq = value(q);
    if (vp > 0) out.push_back(p);
    if ((vp > 0) != (vq > 0)) out.push_back(p + (q - p) * (vp / (vp - vq)));
  }
  return out;
}

// What each picture patch shows from above in a flat layout (page
// coordinates): its footprint less every patch above it. Layers are ordered
// as FlatLayout::layers_at orders them: by height, then by id.
std::vector<Region> visible_regions(const Mechanism& m, const FlatLayout& layout) {
  const size_t n = m.patches.size();
  std::vector<Eigen::AlignedBox2d> boxes(n);
  for (size_t i = 0; i < n; ++i)
    for (const Vec2& v : layout.polygons[i]) boxes[i].extend(v);
  std::vector<Region> visible(n);
  for (size_t p = 0; p < n; ++p) {
    if (!is_picture(m.patches[p])) continue;
    Region above;
    for (size_t q = 0; q < n; ++q) {
      if (q == p || !is_picture(m.patches[q]) || !boxes[p].intersects(boxes[q])) continue;
      const Eigen::Vector3d d = layout.height[q] - layout.height[p];
      if (d[1] == 0.0 && d[2] == 0.0) {
        if (d[0] > 0 || (d[0] == 0 && q < p)) join(above, layout.polygons[q]);
        continue;
      }
      const Eigen::AlignedBox2d box = boxes[q].intersection(boxes[p]);
      const Eigen::Vector4d grown(box.min().x() - 1, box.min().y() - 1, box.max().x() + 1, box.max().y() + 1);
      const std::optional<exact::Polygon> side = exact::from(half_plane(grown, d[0], d[1], d[2]));
      const std::optional<exact::Polygon> footprint = exact::from(layout.polygons[q]);
      if (!side || !footprint) continue;
      Region part;
      part.insert(*footprint);
      part.intersection(*side);
      above.join(part);
    }
    join(visible[p], layout.polygons[p]);
    visible[p].difference(above);
  }
  return visible;
}

// Clipper works on integers: 1e5 units a millimetre (10 nm).
constexpr double kScale = 1e5;
using ClipperLib::Paths;

Paths to_paths(const std::vector<Polygon2>& polygons) {
  Paths paths;
  for (const Polygon2& polygon : polygons) {
    ClipperLib::Path path;
    for (const Vec2& v : polygon)
      path.emplace_back(static_cast<ClipperLib::cInt>(std::llround(v.x() * kScale)),
                        static_cast<ClipperLib::cInt>(std::llround(v.y() * kScale)));
    paths.push_back(std::move(path));
  }
  return paths;
}

Polygon2 to_polygon(const ClipperLib::Path& path) {
  Polygon2 out;
  for (const ClipperLib::IntPoint& p : path)
    out.emplace_back(static_cast<double>(p.X) / kScale, static_cast<double>(p.Y) / kScale);
  return out;
}

Paths boolean(ClipperLib::ClipType type, const Paths& a, const Paths& b) {
  ClipperLib::Clipper clipper;
  clipper.AddPaths(a, ClipperLib::ptSubject, true);
  clipper.AddPaths(b, ClipperLib::ptClip, true);
  Paths out;
  clipper.Execute(type, out, ClipperLib::pftNonZero, ClipperLib::pftNonZero);
  return out;
}

// Grows (positive) or shrinks the shape by `mm`, with round corners.
Paths offset(const Paths& shape, double mm) {
  ClipperLib::ClipperOffset offsetter(2.0, 0.05 * kScale);
  offsetter.AddPaths(shape, ClipperLib::jtRound, ClipperLib::etClosedPolygon);
  Paths out;
  offsetter.Execute(out, mm * kScale);
  return out;
}

// Half the narrowest strip or notch a knife cuts, and a little over: the
// round arcs are drawn as short facets, and a width read across facets
// comes out a little under.
double knife_radius(double limit_mm) { return 0.5 * limit_mm + 0.15; }

// The shape less every part of it narrower than twice `radius`.
Paths opened(const Paths& shape, double radius) { return offset(offset(shape, -radius), radius); }

Region to_region(const Paths& paths) {
  Region region, holes;
  for (const ClipperLib::Path& path : paths) join(ClipperLib::Orientation(path) ? region : holes, to_polygon(path));
  region.difference(holes);
  return region;
}

// A closed boundary as a region. One that touches itself at a vertex (CGAL
// writes outer boundaries and holes so) is not simple, which CGAL refuses:
// Clipper splits it into simple pieces first, so that no part is lost.
Region boundary_region(const Polygon2& boundary) {
  Region region;
  if (const std::optional<exact::Polygon> simple = exact::from(boundary)) {
    region.insert(*simple);
    return region;
  }
  ClipperLib::Clipper clipper;
  clipper.StrictlySimple(true);
  clipper.AddPaths(to_paths({boundary}), ClipperLib::ptSubject, true);
  Paths pieces;
  clipper.Execute(ClipperLib::ctUnion, pieces, ClipperLib::pftNonZero, ClipperLib::pftNonZero);
  return to_region(pieces);
}

// Maps a region point by point (a flat pose: a rotation, maybe a mirror).
template <typename Map>
Region mapped(const Region& region, const Map& map) {
  std::list<exact::PolygonWithHoles> parts;
  region.polygons_with_holes(std::back_inserter(parts));
  auto map_boundary = [&](const exact::Polygon& p) {
    Polygon2 out;
    for (const Vec2& v : exact::to_doubles(p)) out.push_back(map(v));
    return boundary_region(out);
  };
  Region out;
  for (const exact::PolygonWithHoles& part : parts) {
    Region piece = map_boundary(part.outer_boundary());
    for (auto h = part.holes_begin(); h != part.holes_end(); ++h) piece.difference(map_boundary(*h));
    out.join(piece);
  }
  return out;
}

// The least glue two pieces need: the part of `allowed` within a growing
// distance of `seed` (paper the piece keeps), as wide as a knife cuts,
// until it covers `least` mm^2. Nothing when all of `allowed` is too little.
std::optional<Region> glue_near(const Region& seed, const Region& allowed, double least, const CraftLimits& craft) {
  const Paths from = to_paths(to_polygons(seed)), within = to_paths(to_polygons(allowed));
  for (double reach = 1.0; reach <= 64.0; reach *= 2.0) {
    const Paths glue =
        opened(boolean(ClipperLib::ctIntersection, offset(from, reach), within), knife_radius(craft.min_strip_mm));
    double area = 0.0;
    for (const ClipperLib::Path& path : glue) area += ClipperLib::Area(path) / (kScale * kScale);
    if (area < least) continue;
    return to_region(glue);
  }
  return std::nullopt;
}

// The paper a person can cut out of `wanted`, within `whole`: strips
// narrower than the knife's width dropped (unless `must_keep`), notches
// narrower than the craft limit filled, holes filled; the pieces' outer
// boundaries, counter-clockwise.
std::vector<Polygon2> cuttable(const Region& wanted, const Region& must_keep, const Polygon2& whole,
                               const CraftLimits& craft) {
  const Paths patch = to_paths({whole}), keep = boolean(ClipperLib::ctIntersection, to_paths(to_polygons(must_keep)), patch);
  const double strip = knife_radius(craft.min_strip_mm), notch = knife_radius(craft.min_notch_mm);
  Paths shape = opened(to_paths(to_polygons(wanted)), strip);
  shape = offset(offset(boolean(ClipperLib::ctUnion, shape, keep), notch), -notch);
  // Filling a notch may reach across one of the patch's own: what the
  // patch's edge then leaves of it is cut to a knife's width again. Round
  // corners drift by the arcs' tolerance: what must stay (hinge ends on the
  // patch's corners) is put back exactly.
  shape = opened(boolean(ClipperLib::ctIntersection, shape, patch), strip);
  shape = boolean(ClipperLib::ctUnion, shape, keep);
  std::vector<Polygon2> pieces;
  for (ClipperLib::Path& path : shape) {
    if (!ClipperLib::Orientation(path)) continue;  // a hole: filled
    ClipperLib::CleanPolygon(path, 0.001 * kScale);
    Polygon2 piece = to_polygon(path);
    if (piece.size() >= 3) pieces.push_back(std::move(piece));
  }
  return pieces;
}

// The closest points of two polygons' boundaries (vertex to edge, both ways).
std::pair<Vec2, Vec2> closest_points(const Polygon2& a, const Polygon2& b) {
  std::pair<Vec2, Vec2> best{a.front(), b.front()};
  double best_d = 1e300;
  auto scan = [&](const Polygon2& from, const Polygon2& to, bool swapped) {
    for (const Vec2& v : from)
      for (size_t i = 0; i < to.size(); ++i) {
        const Vec2& p = to[i];
        const Vec2& q = to[(i + 1) % to.size()];
        const Vec2 e = q - p;
        const double s = e.squaredNorm() > 0 ? std::clamp((v - p).dot(e) / e.squaredNorm(), 0.0, 1.0) : 0.0;
        const Vec2 w = p + s * e;
        const double d = (w - v).norm();
        if (d < best_d) {
          best_d = d;
          best = swapped ? std::pair{w, v} : std::pair{v, w};
        }
      }
  };
  scan(a, b, false);
  scan(b, a, true);
  return best;
}

// Distance from p to the line through a and b (to a when they coincide).
double distance_to_line(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 d = b - a;
  return d.norm() > 0 ? std::abs(cross(d, p - a)) / d.norm() : (p - a).norm();
}

// Clipper's integer grid moves vertices by up to 10 nm: those that lie on
// the patch's own corners or edges are put back exactly there, so that the
// hinges and the edges shared with other pieces stay where they were. A
// corner is put back from as far as a jog (below): rounding can move it a
// few hundredths of a millimetre along its next edge, which bends the edge
// before it off a hinge that ends there.
Polygon2 on_the_patch(Polygon2 outline, const Polygon2& patch) {
  constexpr double kSnap = 1e-4;
  // Where two cut pieces were joined, jogs of a few hundredths of a
  // millimetre are left that no knife follows.
  constexpr double kJogMm = 0.05;
  for (Vec2& v : outline) {
    Vec2 snapped = v;
    double corner_distance = kJogMm;
    for (const Vec2& corner : patch)
      if ((corner - v).norm() < corner_distance) corner_distance = (corner - v).norm(), snapped = corner;
    double edge_distance = kSnap;
    if (snapped == v)
      for (size_t i = 0; i < patch.size(); ++i) {
        const Vec2& a = patch[i];
        const Vec2& b = patch[(i + 1) % patch.size()];
        const Vec2 e = b - a;
        const Vec2 foot = a + std::clamp((v - a).dot(e) / e.squaredNorm(), 0.0, 1.0) * e;
        if ((foot - v).norm() < edge_distance) edge_distance = (foot - v).norm(), snapped = foot;
      }
    v = snapped;
  }
  outline = remove_duplicate_vertices(outline, 1e-9);
  // Snapping and rounding can fold a vertex back past its neighbour, by
  // less than a micrometre: a spike of no width, which the outline check
  // rightly calls a crossing. And the jogs read as a needle of paper. Both
  // go; the patch's corners stay.
  auto is_corner = [&](const Vec2& v) {
    return std::any_of(patch.begin(), patch.end(), [&](const Vec2& c) { return (c - v).norm() < 1e-9; });
  };
  for (size_t i = 0; outline.size() > 3 && i < outline.size();) {
    const Vec2& before = outline[(i + outline.size() - 1) % outline.size()];
    const Vec2& after = outline[(i + 1) % outline.size()];
    const Vec2 chord = after - before;
    const double t = (outline[i] - before).dot(chord) / std::max(chord.squaredNorm(), 1e-300);
    const double off_line = distance_to_line(outline[i], before, after);
    const bool spike = off_line < 1e-6 && (t < 0.0 || t > 1.0);
    const bool jog = off_line < kJogMm && (t < 0.0 || t > 1.0 || (outline[i] - before).norm() < kJogMm ||
                                           (outline[i] - after).norm() < kJogMm);
    if (spike || (jog && !is_corner(outline[i]))) {
      outline.erase(outline.begin() + static_cast<long>(i));
      i = i > 0 ? i - 1 : 0;
    } else {
      ++i;
    }
  }
  return outline;
}

// The refined outline of one patch from the paper it needs, or nothing
// when it stays as it is.
std::optional<Polygon2> refined_outline(const Patch& patch, const Region& wanted, const Region& must_keep,
                                        const RefineOptions& options) {
  const std::optional<exact::Polygon> whole = exact::from(patch.polygon);
  if (!whole) return std::nullopt;
  std::vector<Polygon2> pieces = cuttable(wanted, must_keep, patch.polygon, options.craft);
  pieces.erase(std::remove_if(pieces.begin(), pieces.end(),
                              [&](const Polygon2& p) { return std::abs(signed_area(p)) < options.min_piece_mm2; }),
               pieces.end());
  if (pieces.empty()) return std::nullopt;
  std::sort(pieces.begin(), pieces.end(),
            [](const Polygon2& a, const Polygon2& b) { return std::abs(signed_area(a)) > std::abs(signed_area(b)); });
  // One piece of paper: the others joined to the largest by the shortest
  // strip a knife can cut, within the patch.
  Region outline;
  join(outline, pieces.front());
  Polygon2 joined = pieces.front();
  for (size_t i = 1; i < pieces.size(); ++i) {
    const auto [from, to] = closest_points(pieces[i], joined);
    join(outline, pieces[i]);
    // Along the shortest line, one and a half knife's widths wide (6 mm)
    // where that lies within the patch: 5 mm left necks of 3.7 mm where a
    // bridge met a piece at a slant. Else a knife's width on either side of
    // the line, so that a bridge along the patch's edge keeps that width
    // within it.
    if ((to - from).norm() > 1e-9) {
      const Vec2 along = (to - from).normalized();  // reaching into both pieces
      const auto bridge = [&](double half_width) {
        Region b;
        join(b, strip(from - half_width * along, to + half_width * along, half_width));
        return b;
      };
      Region narrow = bridge(0.75 * options.craft.min_strip_mm), within = narrow;
      within.intersection(*whole);
      outline.join(exact::area(narrow) - exact::area(within) < 0.01 ? narrow : bridge(options.craft.min_strip_mm));
    }
    outline.intersection(*whole);
    std::list<exact::PolygonWithHoles> parts;
    outline.polygons_with_holes(std::back_inserter(parts));
    if (parts.size() != 1) return std::nullopt;
    joined = exact::to_doubles(parts.front().outer_boundary());
  }
  std::list<exact::PolygonWithHoles> parts;
  outline.polygons_with_holes(std::back_inserter(parts));
  if (parts.size() != 1) return std::nullopt;
  joined = exact::to_doubles(parts.front().outer_boundary());
  if (pieces.size() > 1) {
    // A bridge's square ends stick out past the round pieces it joins, as
    // lips no knife follows: cut to a knife's width once more.
    const Paths keep = boolean(ClipperLib::ctIntersection, to_paths(to_polygons(must_keep)), to_paths({patch.polygon}));
    Paths tidy = boolean(ClipperLib::ctUnion, opened(to_paths({joined}), knife_radius(options.craft.min_strip_mm)), keep);
    if (tidy.size() == 1 && ClipperLib::Orientation(tidy.front())) {
      ClipperLib::CleanPolygon(tidy.front(), 0.001 * kScale);
      joined = to_polygon(tidy.front());
    }
  }
  if (std::abs(signed_area(patch.polygon)) - std::abs(signed_area(joined)) < options.min_gain_mm2) return std::nullopt;
  return on_the_patch(joined, patch.polygon);
}

// What must still hold once paper is cut: every check the solver's designs
// pass. Empty when it holds; otherwise why, and the patches at fault.
struct FailedCheck {
  std::string why;
  std::vector<int> patches;
};

FailedCheck failed_check(const Design& design) {
  const DesignCheck check = check_design(design);
  if (check.ok()) return {};
  FailedCheck failed{check.failures.front(), {}};
  if (check.kinematics_ok() && !check.collisions.collisions.empty())
    for (int p : check.collisions.collisions.front().patches)
      if (p >= 0) failed.patches.push_back(p);
  return failed;
}

// The design with `changed` outlines over `base` and `outlines`, checked
// as failed_check does. Empty when it holds; otherwise why, and the changed
// patches to blame (all of them when the failure names none).
FailedCheck check_changed(Design& design, const Mechanism& base, const Outlines& outlines,
                          const std::map<int, Polygon2>& changed) {
  Outlines trial = outlines;
  for (const auto& [id, polygon] : changed) trial[id] = polygon;
  FailedCheck failed;
  design.mechanism = base;
  try {
    apply_outlines(design.mechanism, trial);
    design.outlines = trial;
    failed = failed_check(design);
  } catch (const Error& e) {
    failed.why = e.what();
  }
  if (failed.why.empty()) return failed;
  std::vector<int> at_fault;
  for (int id : failed.patches)
    if (changed.count(id)) at_fault.push_back(id);
  if (at_fault.empty())
    for (const auto& change : changed) at_fault.push_back(change.first);
  failed.patches = std::move(at_fault);
  return failed;
}

// The pull-tab's pieces are printed whole: a person pulls on them.
bool croppable(const Patch& patch) { return patch.role != PatchRole::Tab; }

// The stretch of a hinge its patches keep, as distances from line[0].
using Stretch = std::pair<double, double>;

// Whether the hinge may be shortened: it runs along the edges of two
// croppable patches (apply_outlines keeps any other whole).
bool shortenable(const Mechanism& m, const Hinge& h) {
  return std::all_of(std::begin(h.patches), std::end(h.patches), [&](int p) {
    const Patch& patch = m.patches[static_cast<size_t>(p)];
    return croppable(patch) && distance_to_boundary(patch.polygon, h.line[0]) < kOutlineToleranceMm &&
           distance_to_boundary(patch.polygon, h.line[1]) < kOutlineToleranceMm &&
           distance_to_boundary(patch.polygon, 0.5 * (h.line[0] + h.line[1])) < kOutlineToleranceMm;
  });
}

// Each hinge's stretch grown over the paper either of its patches has
// within `reach` of it (`paper`, in their frames), and to at least a working
// hinge's length (evenly about that paper, or about the middle when there is
// none), and whole where what is left at an end would be shorter. `from`
// are the stretches so far (empty: none yet).
std::vector<Stretch> kept_hinges(const Mechanism& m, const std::vector<Region>& paper, double reach,
                                 const std::vector<Stretch>& from, const CraftLimits& craft) {
  std::vector<Stretch> kept;
  for (const Hinge& h : m.hinges) {
    const Vec2 a = h.line[0];
    const double length = (h.line[1] - a).norm();
    kept.emplace_back(0.0, length);
    if (length <= craft.min_hinge_mm || !shortenable(m, h)) continue;
    const Vec2 d = (h.line[1] - a) / length;
    auto [lo, hi] = from.empty() ? Stretch{length, 0.0} : from[static_cast<size_t>(h.id)];
    for (int p : h.patches) {
      Region near;
      join(near, strip(a, h.line[1], reach));
      near.intersection(paper[static_cast<size_t>(p)]);
      for (const Polygon2& piece : to_polygons(near))
        for (const Vec2& v : piece) lo = std::min(lo, d.dot(v - a)), hi = std::max(hi, d.dot(v - a));
    }
    lo = std::clamp(lo, 0.0, length), hi = std::clamp(hi, 0.0, length);
    if (lo > hi) lo = hi = 0.5 * length;
    if (hi - lo < craft.min_hinge_mm) {
      const double middle = std::clamp(0.5 * (lo + hi), 0.5 * craft.min_hinge_mm, length - 0.5 * craft.min_hinge_mm);
      lo = middle - 0.5 * craft.min_hinge_mm, hi = middle + 0.5 * craft.min_hinge_mm;
    }
    // A stub shorter than a working hinge left at either end saves little
    // paper, and next to a sharp corner of the patch it is a sliver.
    if (lo < craft.min_hinge_mm) lo = 0.0;
    if (hi > length - craft.min_hinge_mm) hi = length;
    kept.back() = {lo, hi};
  }
  return kept;
}

// The strip a slide patch keeps from its hinge to its far edge, as wide as
// a hinge strip either side, so that it stays through its slit over the
// whole motion: where it costs least beyond the paper the slide needs.
Polygon2 slide_spine(const Slider& slider, const Region& needed, const CraftLimits& craft) {
  const double w = craft.min_strip_mm;
  const Line2& hinge = slider.hinge_line;
  const Vec2 up = slider.towards_slit * slider.length;
  auto spine_at = [&](double x) {
    const double lo = std::max(slider.hinge_start, x - w), hi = std::min(slider.hinge_end, x + w);
    return Polygon2{hinge.at(lo), hinge.at(hi), hinge.at(hi) + up, hinge.at(lo) + up};
  };
  Polygon2 best;
  double best_cost = 1e300;
  constexpr int kPlaces = 16;
  for (int k = 0; k <= kPlaces; ++k) {
    const double x = slider.hinge_start + w + (slider.hinge_end - slider.hinge_start - 2 * w) * k / kPlaces;
    Polygon2 spine = spine_at(x);
    if (signed_area(spine) < 0) std::reverse(spine.begin(), spine.end());
    Region extra;
    join(extra, spine);
    extra.difference(needed);
    const double cost = exact::area(extra);
    if (cost < best_cost - 1e-6) best_cost = cost, best = std::move(spine);
  }
  return best;
}

// The paper each patch must keep whatever the pictures: its hinges' strips
// over their kept stretches, slit surrounds, and a slide's spine (in its
// flat frame). `needed` is the paper the patch needs to show the pictures.
Region kept_anyway(const Mechanism& m, const Patch& patch, const std::vector<Stretch>& hinges, const Region& needed,
                   const CraftLimits& craft) {
  Region keep;
  for (const Hinge& h : m.hinges)
    if (h.patches[0] == patch.id || h.patches[1] == patch.id) {
      const auto [lo, hi] = hinges[static_cast<size_t>(h.id)];
      const Vec2 d = (h.line[1] - h.line[0]).normalized();
      join(keep, strip(h.line[0] + lo * d, h.line[0] + hi * d, craft.min_strip_mm));
    }
  for (const Slit& s : m.slits)
    if (s.patch == patch.id) {
      const Vec2 along = (s.line[1] - s.line[0]).normalized() * craft.min_strip_mm;
      join(keep, strip(s.line[0] - along, s.line[1] + along, craft.min_strip_mm));
    }
  for (const Slider& slider : m.sliders)
    if (slider.patch == patch.id) join(keep, slide_spine(slider, needed, craft));
  return keep;
}

// Per patch, the points of its flat frame inside both pictures: the source
// where the patch lies in the first state, the target where it lands in the
// second. Paper there is never redundant.
std::vector<Region> inside_both(const Mechanism& m, const Pattern* const patterns[2]) {
  std::vector<Region> in_both(m.patches.size());
  for (int state = 0; state < 2; ++state) {
    const std::vector<Pose> poses = patch_poses(m, static_cast<double>(state));
    const Region picture = exact::picture_region(*patterns[state]);
    for (size_t p = 0; p < m.patches.size(); ++p) {
      if (!croppable(m.patches[p])) continue;
      const FlatMap map(poses[p]);
      Region inside = mapped(picture, [&](const Vec2& v) { return map.to_frame(v); });
      if (state == 0)
        in_both[p] = std::move(inside);
      else
        in_both[p].intersection(inside);
    }
  }
  return in_both;
}

// The patch grown into `room` (paper inside both pictures that no other
// piece of its body holds): the parts of it that touch the patch, never
// across one of the hinges along its edge, or, `within_hinges`, only on
// the patch's side of those hinges' lines (paper past a hinge's line turns
// the other way about it), as far as a knife can cut it. Nothing when it
// would not gain `min_gain_mm2`. A slitted patch is left as it is: the
// checks let a slide pass through its patch's paper near the slit. So is
// a slide: its slit is cut to its width.
std::optional<Polygon2> grown_outline(const Mechanism& m, const Patch& patch, Region room, bool within_hinges,
                                      const RefineOptions& options) {
  if (patch.role == PatchRole::Slide) return std::nullopt;
  if (std::any_of(m.slits.begin(), m.slits.end(), [&](const Slit& s) { return s.patch == patch.id; })) return std::nullopt;
  const std::optional<exact::Polygon> own = exact::from(patch.polygon);
  if (!own) return std::nullopt;
  Vec2 centre = Vec2::Zero();
  for (const Vec2& v : patch.polygon) centre += v;
  centre /= static_cast<double>(patch.polygon.size());
  const Eigen::Vector4d everywhere(-1e4, -1e4, 1e4, 1e4);
  for (const Hinge& h : m.hinges) {
    if (h.patches[0] != patch.id && h.patches[1] != patch.id) continue;
    if (distance_to_boundary(patch.polygon, 0.5 * (h.line[0] + h.line[1])) > 1e-3) continue;  // across it: stays inside
    const Vec2 a = h.line[0], d = h.line[1] - h.line[0];
    double b = -d.y(), c = d.x(), k = -(b * a.x() + c * a.y());  // k + b x + c y > 0 on the patch's side
    if (k + b * centre.x() + c * centre.y() < 0) b = -b, c = -c, k = -k;
    if (within_hinges) {
      if (const std::optional<exact::Polygon> side = exact::from(half_plane(everywhere, k, b, c))) room.intersection(*side);
    } else {
      // The hinge stays on the edge: nothing grows across the hinge itself.
      const Vec2 out = -Vec2(b, c).normalized() * (2.0 * options.craft.min_strip_mm);
      const Vec2 along = d.normalized() * options.craft.min_strip_mm;
      const Polygon2 beyond = {a - along, h.line[1] + along, h.line[1] + along + out, a - along + out};
      if (const std::optional<exact::Polygon> across = exact::from(beyond)) room.difference(*across);
    }
  }
  // The parts of the room that touch the patch, grown into it by a hair so
  // that those meeting it along an edge count.
  const std::vector<Polygon2> touching = to_polygons(to_region(offset(to_paths({patch.polygon}), 0.05)));
  Region near;
  for (const Polygon2& p : touching) join(near, p);
  Region grown;
  grown.insert(*own);
  std::list<exact::PolygonWithHoles> parts;
  room.polygons_with_holes(std::back_inserter(parts));
  for (const exact::PolygonWithHoles& part : parts) {
    Region meet = near;
    meet.intersection(part);
    if (!meet.is_empty()) grown.join(part);
  }
  std::list<exact::PolygonWithHoles> whole;
  grown.polygons_with_holes(std::back_inserter(whole));
  if (whole.size() != 1) return std::nullopt;
  const Polygon2 outer = exact::to_doubles(whole.front().outer_boundary());
  Region own_paper;
  own_paper.insert(*own);
  std::vector<Polygon2> pieces = cuttable(grown, own_paper, outer, options.craft);
  if (pieces.empty()) return std::nullopt;
  const auto largest = std::max_element(pieces.begin(), pieces.end(), [](const Polygon2& a, const Polygon2& b) {
    return std::abs(signed_area(a)) < std::abs(signed_area(b));
  });
  if (std::abs(signed_area(*largest)) - std::abs(signed_area(patch.polygon)) < options.min_gain_mm2) return std::nullopt;
  return on_the_patch(*largest, patch.polygon);
}

// Grows the design's patches into the paper that lies inside both
// pictures, which shows each picture where it lands and lets the crop cut
// paper that shows one picture only (refine, below). Every growth must
// keep its patch's hinges (apply_outlines), then all together are checked
// over the motion, and the patches a failure names try again within their
// hinges' lines, then stay as they were. `in_both` is inside_both's.
// Records the grown patches and the paper added in `report`.
void grow(Design& design, const std::vector<Region>& in_both, const RefineOptions& options, RefinementReport& report) {
  const Mechanism before = design.mechanism;
  const Outlines outlines = design.outlines;
  std::map<int, Polygon2> growths;
  std::set<int> within_hinges, given_up;
  // A patch whose growth breaks a rule tries again within its hinges' lines
  // (the next round), then stays as it was.
  const auto try_again = [&](int id) {
    if (!within_hinges.insert(id).second) given_up.insert(id);
    return !given_up.count(id);
  };
  for (bool again = true; again;) {
    again = false;
    std::map<int, Region> body_paper;
    for (const Patch& p : before.patches) join(body_paper[p.body], p.polygon);
    for (const auto& [id, polygon] : growths) join(body_paper[before.patches[static_cast<size_t>(id)].body], polygon);
    for (const Patch& patch : before.patches) {
      if (!croppable(patch) || growths.count(patch.id) || given_up.count(patch.id)) continue;
      Region room = in_both[static_cast<size_t>(patch.id)];
      room.difference(body_paper[patch.body]);
      std::optional<Polygon2> outline = grown_outline(before, patch, room, within_hinges.count(patch.id) > 0, options);
      if (!outline) {
        given_up.insert(patch.id);
        continue;
      }
      try {
        Mechanism trial = before;
        apply_outlines(trial, {{patch.id, *outline}});
      } catch (const Error&) {
        again = try_again(patch.id) || again;
        continue;
      }
      join(body_paper[patch.body], *outline);
      growths[patch.id] = std::move(*outline);
    }
    if (growths.empty()) continue;
    const FailedCheck failed = check_changed(design, before, outlines, growths);
    for (int id : failed.patches) {
      growths.erase(id);
      again = try_again(id) || again;
    }
    again = again || !failed.why.empty();
  }
  if (growths.empty()) {
    design.mechanism = before;
    design.outlines = outlines;
  }
  for (const auto& [id, polygon] : growths) {
    report.grown_patches.push_back(id);
    report.added_mm2 += std::abs(signed_area(polygon)) - std::abs(signed_area(before.patches[static_cast<size_t>(id)].polygon));
  }
}

// One round of cuts: each croppable patch cut to the paper it needs
// (`needed`, in its frame), its hinges' strips over `hinges`, its slit
// surrounds and its glue, and checked on its own (apply_outlines). A cut
// that breaks its patch's hinges or slits is left out, and `kept_whole`
// says why. The strips and surrounds (must_keep) are kept exactly; all
// else a piece wants (what is seen, its glue) is cut to what a knife can
// follow, so a sliver of seen paper or glue that cannot be widened is
// dropped, not printed.
std::map<int, Polygon2> cut_patches(const Mechanism& m, const std::vector<Region>& needed,
                                    const std::vector<Stretch>& hinges, const RefineOptions& options,
                                    std::vector<KeptWhole>& kept_whole) {
  const size_t n = m.patches.size();
  std::vector<Region> wanted(n), must_keep(n), glue_of(n);
  std::map<int, Polygon2> cuts;
  for (size_t p = 0; p < n; ++p) {
    if (!croppable(m.patches[p])) continue;
    must_keep[p] = kept_anyway(m, m.patches[p], hinges, needed[p], options.craft);
    wanted[p] = must_keep[p];
    wanted[p].join(needed[p]);
  }
  // Glue: a piece and its host need enough of their overlap to hold. Where
  // both keep paper anyway is the first choice: it adds nothing either
  // shows. Else as little more as holds, next to the paper the piece keeps.
  // A piece left whole (the pull-tab's) keeps its whole overlap.
  for (const Patch& piece : m.patches) {
    if (piece.glued_to < 0) continue;
    const Patch& host = m.patches[static_cast<size_t>(piece.glued_to)];
    Region overlap;
    join(overlap, piece.polygon);
    Region host_region;
    join(host_region, host.polygon);
    overlap.intersection(host_region);
    Region glue = overlap;
    glue.intersection(wanted[static_cast<size_t>(piece.id)]);
    glue.intersection(wanted[static_cast<size_t>(host.id)]);
    glue = to_region(opened(to_paths(to_polygons(glue)), knife_radius(options.craft.min_strip_mm)));
    std::optional<Region> enough;
    if (croppable(piece) && exact::area(glue) < options.min_glue_mm2) {
      Region either = wanted[static_cast<size_t>(piece.id)];
      either.join(wanted[static_cast<size_t>(host.id)]);
      either.intersection(overlap);
      // Grown from the paper the piece keeps, or, when it keeps none, from
      // one point of the overlap: the least glue that holds it.
      Region seed = wanted[static_cast<size_t>(piece.id)];
      if (seed.is_empty()) {
        const std::vector<Polygon2> start = to_polygons(either.is_empty() ? overlap : either);
        if (!start.empty()) join(seed, strip(start.front().front(), start.front().front() + Vec2(0.5, 0.0), 0.5));
      }
      enough = glue_near(seed, either, options.min_glue_mm2, options.craft);
      if (!enough) enough = glue_near(seed, overlap, options.min_glue_mm2, options.craft);
      if (enough) glue.join(*enough);
    }
    if (!croppable(piece) || (exact::area(glue) < options.min_glue_mm2 && !enough)) {
      // A piece left whole, or one whose overlap is too thin to grow glue
      // in (a flat tab across a hinge line, a sliver of a narrow host): the
      // whole overlap, and a knife's width of each beside the other, so that
      // it still holds. Not a band round the whole piece: with its holes
      // filled, that kept all of it.
      const double width = options.craft.min_strip_mm;
      glue = overlap;
      for (const auto& [one, other] : {std::pair{&piece, &host}, std::pair{&host, &piece}}) {
        Region beside = to_region(offset(to_paths({other->polygon}), width));
        Region own;
        join(own, one->polygon);
        beside.intersection(own);
        glue.join(beside);
      }
    }
    for (const Patch* p : {&piece, &host})
      if (croppable(*p)) {
        wanted[static_cast<size_t>(p->id)].join(glue);
        glue_of[static_cast<size_t>(p->id)].join(glue);
      }
  }

  // Each cut on its own first: a cut that breaks its patch's hinges or
  // slits is undone for that patch.
  auto cut_patch = [&](const Patch& patch, bool glue_exactly) {
    cuts.erase(patch.id);
    Region within;
    join(within, patch.polygon);
    const size_t id = static_cast<size_t>(patch.id);
    Region keep = must_keep[id];
    if (glue_exactly) keep.join(glue_of[id]);
    wanted[id].intersection(within);
    keep.intersection(within);
    std::optional<Polygon2> outline = refined_outline(patch, wanted[id], keep, options);
    if (!outline && !glue_exactly && !glue_of[id].is_empty()) {
      // Nothing the piece wants is as wide as a knife cuts: its glue alone.
      keep.join(glue_of[id]);
      keep.intersection(within);
      outline = refined_outline(patch, wanted[id], keep, options);
    }
    if (!outline) return;
    Mechanism trial = m;
    try {
      apply_outlines(trial, {{patch.id, *outline}});
      cuts[patch.id] = std::move(*outline);
    } catch (const Error& e) {
      kept_whole.push_back({patch.id, e.what()});
    }
  };
  for (const Patch& patch : m.patches)
    if (croppable(patch)) cut_patch(patch, false);
  // Cutting rounds the glue's corners too, and it may no longer hold: that
  // pair keeps its glue exactly.
  auto paper_of = [&](const Patch& p) {
    Region region;
    join(region, cuts.count(p.id) ? cuts.at(p.id) : p.polygon);
    return region;
  };
  for (const Patch& piece : m.patches) {
    if (piece.glued_to < 0) continue;
    const Patch& host = m.patches[static_cast<size_t>(piece.glued_to)];
    Region whole_overlap, host_paper;
    join(whole_overlap, piece.polygon);
    join(host_paper, host.polygon);
    whole_overlap.intersection(host_paper);
    Region overlap = paper_of(piece);
    overlap.intersection(paper_of(host));
    if (exact::area(overlap) >= std::min(options.min_glue_mm2, exact::area(whole_overlap)) - 1e-6) continue;
    for (const Patch* p : {&piece, &host})
      if (croppable(*p)) cut_patch(*p, true);
  }
  return cuts;
}

}  // namespace

RefinementReport refine(Design& design, const Pattern& source, const Pattern& target, const RefineOptions& options) {
  RefinementReport report;
  const Mechanism& m = design.mechanism;
  report.before = coverage_areas(m, source, target);
  const Pattern* patterns[2] = {&source, &target};
  // Where each patch's frame lies inside both pictures depends on the
  // motion alone, which growth leaves as it is.
  const std::vector<Region> inside = inside_both(m, patterns);
  grow(design, inside, options, report);
  const size_t n = m.patches.size();

  // The paper each patch needs, in its flat frame: all of its paper inside
  // both pictures (never redundant), and what it shows from above inside a
  // picture, unless that paper shows that picture only (in the other state
  // it lies outside the other picture) and paper inside both pictures lies
  // under it: cut, it leaves that paper to show the picture there.
  std::vector<Region> needed = inside;
  for (size_t p = 0; p < n; ++p) {
    Region paper;
    join(paper, m.patches[p].polygon);
    needed[p].intersection(paper);
  }
  const std::vector<Region> in_both = needed;
  for (int state = 0; state < 2; ++state) {
    const FlatLayout layout = flat_layout(m, state == 0 ? FlatState::Untransformed : FlatState::Transformed);
    const std::vector<Pose> poses = patch_poses(m, static_cast<double>(state));
    const Region picture = exact::picture_region(*patterns[state]);
    std::vector<Region> visible = visible_regions(m, layout);
    Region both_anywhere, one_picture_seen;
    for (size_t p = 0; p < n; ++p) {
      const FlatMap map(poses[p]);
      const Region both = mapped(in_both[p], [&](const Vec2& v) { return map.to_page(v); });
      both_anywhere.join(both);
      visible[p].intersection(picture);
      Region one_picture = visible[p];
      one_picture.difference(both);
      one_picture_seen.join(one_picture);
    }
    Region shown_instead = one_picture_seen;
    shown_instead.intersection(both_anywhere);
    for (size_t p = 0; p < n; ++p) {
      if (!croppable(m.patches[p])) continue;
      const FlatMap map(poses[p]);
      const auto to_frame = [&](const Vec2& v) { return map.to_frame(v); };
      Region seen = mapped(visible[p], to_frame);
      seen.difference(mapped(shown_instead, to_frame));
      needed[p].join(seen);
    }
  }
  // Each hinge keeps a strip only along the stretch where its patches need
  // paper. Where a cut still leaves paper of either patch close to the
  // hinge's line past that stretch, the two patches' edges would leave a
  // notch between them there that no knife follows: the stretch grows over
  // it and all are cut again.
  const Outlines outlines = design.outlines;
  std::map<int, Polygon2> cuts;
  std::vector<Stretch> hinges = kept_hinges(m, needed, options.craft.min_strip_mm, {}, options.craft);
  const size_t reported = report.kept_whole.size();
  for (int round = 0; round < 3; ++round) {
    report.kept_whole.resize(reported);
    cuts = cut_patches(m, needed, hinges, options, report.kept_whole);
    std::vector<Region> kept(n);
    for (const Patch& patch : m.patches)
      join(kept[static_cast<size_t>(patch.id)], cuts.count(patch.id) ? cuts.at(patch.id) : patch.polygon);
    std::vector<Stretch> longer = kept_hinges(m, kept, 0.5 * options.craft.min_notch_mm, hinges, options.craft);
    if (longer == hinges) break;
    hinges = std::move(longer);
  }
  // Then all together, checked over the motion; the patches a failure names
  // keep their whole paper, and the rest is checked again.
  const Mechanism unrefined = design.mechanism;
  for (;;) {
    // Where nothing is to blame on one cut, every patch keeps its paper.
    const FailedCheck failed = check_changed(design, unrefined, outlines, cuts);
    if (failed.why.empty()) break;
    for (int id : failed.patches) {
      report.kept_whole.push_back({id, failed.why});
      cuts.erase(id);
    }
    if (cuts.empty()) {
      design.mechanism = unrefined;
      design.outlines = outlines;
      break;
    }
  }
  for (const auto& [id, polygon] : cuts) {
    report.removed_mm2 += std::abs(signed_area(unrefined.patches[static_cast<size_t>(id)].polygon)) - std::abs(signed_area(polygon));
    report.cropped_patches.push_back(id);
  }
  report.after = coverage_areas(design.mechanism, source, target);
  design.refinement = report;
  return report;
}

}  // namespace popup
