#include "popup/refinement.h"

#include <CGAL/convex_hull_2.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <list>

#include "exact_polygons.h"
#include "popup/collision.h"
#include "popup/error.h"
#include "popup/invariants.h"
#include "popup/motion.h"

namespace popup {

namespace {

using ExactPolygon = exact::Polygon;
using ExactPolygonWithHoles = exact::PolygonWithHoles;
using exact::Region;

double area(const Region& region) {
  std::list<ExactPolygonWithHoles> parts;
  region.polygons_with_holes(std::back_inserter(parts));
  double total = 0.0;
  for (const ExactPolygonWithHoles& part : parts) {
    total += CGAL::to_double(part.outer_boundary().area());
    for (auto h = part.holes_begin(); h != part.holes_end(); ++h) total -= std::abs(CGAL::to_double(h->area()));
  }
  return total;
}

// A picture's shape as a region, mapped by `to_frame` (page -> a patch's flat frame).
template <typename Map>
Region picture_region(const Pattern& pattern, const Map& to_frame) {
  auto mapped = [&](const Polygon2& polygon) {
    Polygon2 out;
    for (const Vec2& v : polygon) out.push_back(to_frame(v));
    return exact::from(out);
  };
  Region region;
  const std::optional<ExactPolygon> outline = mapped(pattern.outline_mm());
  if (!outline) return region;
  region.insert(*outline);
  for (const Polygon2& hole : pattern.holes_mm())
    if (const std::optional<ExactPolygon> h = mapped(hole)) region.difference(*h);
  return region;
}

// The rectangle within `half_width` of the segment [a, b].
Polygon2 strip(const Vec2& a, const Vec2& b, double half_width) {
  const Vec2 n = Vec2(-(b - a).y(), (b - a).x()).normalized() * half_width;
  return {a - n, b - n, b + n, a + n};
}

// The page position of a flat-frame point of a patch in a flat state, and back.
struct FlatMap {
  Eigen::Matrix2d linear;
  Vec2 offset;
  explicit FlatMap(const Pose& pose) : linear(pose.linear().topLeftCorner<2, 2>()), offset(pose.translation().head<2>()) {}
  Vec2 to_frame(const Vec2& page) const { return linear.transpose() * (page - offset); }
  Vec2 to_page(const Vec2& frame) const { return linear * frame + offset; }
};

// The paper of `patch` that must stay whatever the pictures show.
Region kept_anyway(const Mechanism& m, const Patch& patch, const RefineOptions& options) {
  Region keep;
  auto add = [&](const Polygon2& polygon) {
    if (const std::optional<ExactPolygon> p = exact::from(polygon)) keep.join(*p);
  };
  for (const Hinge& h : m.hinges)
    if (h.patches[0] == patch.id || h.patches[1] == patch.id) add(strip(h.line[0], h.line[1], options.hinge_strip_mm));
  for (const Slit& s : m.slits)
    if (s.patch == patch.id) {
      const Vec2 along = (s.line[1] - s.line[0]).normalized() * options.slit_strip_mm;
      add(strip(s.line[0] - along, s.line[1] + along, options.slit_strip_mm));
    }
  if (patch.glued_to >= 0) add(m.patches[static_cast<size_t>(patch.glued_to)].polygon);
  for (const Patch& other : m.patches)
    if (other.glued_to == patch.id) add(other.polygon);
  return keep;
}

// The refined outline of one patch, or nothing when it stays as it is.
std::optional<Polygon2> refined_outline(const Mechanism& m, const Patch& patch, const Pose pose[2],
                                        const Pattern* patterns[2], const RefineOptions& options) {
  const std::optional<ExactPolygon> whole = exact::from(patch.polygon);
  if (!whole) return std::nullopt;
  Region wanted = kept_anyway(m, patch, options);
  for (int state = 0; state < 2; ++state) {
    const FlatMap map(pose[state]);
    wanted.join(picture_region(*patterns[state], [&](const Vec2& p) { return map.to_frame(p); }));
  }
  wanted.intersection(*whole);

  std::list<ExactPolygonWithHoles> parts;
  wanted.polygons_with_holes(std::back_inserter(parts));
  parts.remove_if([&](const ExactPolygonWithHoles& part) {
    return CGAL::to_double(part.outer_boundary().area()) < options.min_piece_mm2;
  });
  if (parts.empty()) return std::nullopt;
  ExactPolygon outline = parts.front().outer_boundary();
  if (parts.size() > 1) {
    std::vector<exact::Kernel::Point_2> points, hull;
    for (const ExactPolygonWithHoles& part : parts)
      points.insert(points.end(), part.outer_boundary().vertices_begin(), part.outer_boundary().vertices_end());
    CGAL::convex_hull_2(points.begin(), points.end(), std::back_inserter(hull));
    Region joined;
    joined.insert(ExactPolygon(hull.begin(), hull.end()));
    joined.intersection(*whole);
    std::list<ExactPolygonWithHoles> pieces;
    joined.polygons_with_holes(std::back_inserter(pieces));
    if (pieces.size() != 1) return std::nullopt;
    outline = pieces.front().outer_boundary();
  }
  if (CGAL::to_double(whole->area() - outline.area()) < options.min_gain_mm2) return std::nullopt;
  return exact::to_doubles(outline);
}

// What must still hold once paper is cut: every check the solver's designs pass.
std::string failed_check(const Design& design) {
  const Motion motion = sample_motion(design.mechanism);
  const InvariantReport invariants = check_invariants(design.mechanism, motion);
  if (!invariants.ok()) return "the kinematic invariants fail: " + invariants.failures.front();
  CollisionOptions collision;
  collision.ground_collision = design.ground_collision();
  const CollisionReport report = find_collisions(design.mechanism, collision);
  if (!report.collision_free) {
    const Collision& c = report.collisions.front();
    return "patches " + std::to_string(c.patches[0]) + " and " +
           (c.patches[1] < 0 ? std::string("the page") : std::to_string(c.patches[1])) + " collide";
  }
  return "";
}

}  // namespace

CoverageAreas coverage_areas(const Mechanism& mechanism, const Pattern& source, const Pattern& target) {
  CoverageAreas areas;
  areas.paper = picture_area(mechanism);
  const Pattern* patterns[2] = {&source, &target};
  for (int state = 0; state < 2; ++state) {
    const std::vector<Pose> poses = patch_poses(mechanism, static_cast<double>(state));
    Region paper;
    for (const Patch& p : mechanism.patches) {
      if (!is_picture(p)) continue;
      const FlatMap map(poses[static_cast<size_t>(p.id)]);
      Polygon2 footprint;
      for (const Vec2& v : p.polygon) footprint.push_back(map.to_page(v));
      if (const std::optional<ExactPolygon> e = exact::from(footprint)) paper.join(*e);
    }
    const Region picture = picture_region(*patterns[state], [](const Vec2& v) { return v; });
    Region redundant = paper, unrepresented = picture;
    redundant.difference(picture);
    unrepresented.difference(paper);
    areas.redundant[state] = area(redundant);
    areas.unrepresented[state] = area(unrepresented);
  }
  return areas;
}

RefinementReport refine(Design& design, const Pattern& source, const Pattern& target, const RefineOptions& options) {
  RefinementReport report;
  report.before = coverage_areas(design.mechanism, source, target);
  const Design unrefined = design;
  const std::vector<Pose> poses[2] = {patch_poses(design.mechanism, 0.0), patch_poses(design.mechanism, 1.0)};
  const Pattern* patterns[2] = {&source, &target};

  Outlines outlines = design.outlines;
  for (const Patch& patch : design.mechanism.patches) {
    if (patch.role == PatchRole::Ground || patch.role == PatchRole::Tab || patch.role == PatchRole::Slide) continue;
    const Pose pose[2] = {poses[0][static_cast<size_t>(patch.id)], poses[1][static_cast<size_t>(patch.id)]};
    if (std::optional<Polygon2> outline = refined_outline(design.mechanism, patch, pose, patterns, options)) {
      report.removed_mm2 += std::abs(signed_area(patch.polygon)) - std::abs(signed_area(*outline));
      outlines[patch.id] = std::move(*outline);
      report.cropped_patches.push_back(patch.id);
    }
  }
  try {
    apply_outlines(design.mechanism, outlines);
    design.outlines = outlines;
    report.undone_why = failed_check(design);
  } catch (const Error& e) {
    report.undone_why = e.what();
  }
  if (!report.undone_why.empty()) {
    design = unrefined;
    report.undone = true;
    report.cropped_patches.clear();
    report.removed_mm2 = 0.0;
  }
  report.after = coverage_areas(design.mechanism, source, target);
  design.refinement = to_json(report);
  return report;
}

nlohmann::json to_json(const RefinementReport& report) {
  auto areas = [](const CoverageAreas& a) {
    return nlohmann::json{{"redundant_mm2", {a.redundant[0], a.redundant[1]}},
                          {"unrepresented_mm2", {a.unrepresented[0], a.unrepresented[1]}},
                          {"paper_mm2", a.paper}};
  };
  nlohmann::json j{{"before", areas(report.before)},
                   {"after", areas(report.after)},
                   {"cropped_patches", report.cropped_patches},
                   {"removed_mm2", report.removed_mm2}};
  if (report.undone) j["undone"] = report.undone_why;
  return j;
}

}  // namespace popup
