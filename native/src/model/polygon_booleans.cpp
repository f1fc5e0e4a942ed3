#include "popup/polygon_booleans.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <list>

#include "exact_polygons.h"

namespace popup {

namespace exact {

std::optional<Polygon> from(const Polygon2& polygon) {
  const Polygon2 clean = remove_duplicate_vertices(polygon, 1e-9);
  if (clean.size() < 3) return std::nullopt;
  Polygon p;
  for (const Vec2& v : clean) p.push_back(Kernel::Point_2(v.x(), v.y()));
  if (!p.is_simple()) return std::nullopt;
  if (p.orientation() == CGAL::COLLINEAR) return std::nullopt;
  if (p.orientation() == CGAL::CLOCKWISE) p.reverse_orientation();
  return p;
}

Polygon2 to_doubles(const Polygon& polygon) {
  Polygon2 out;
  for (auto v = polygon.vertices_begin(); v != polygon.vertices_end(); ++v)
    out.emplace_back(CGAL::to_double(v->x()), CGAL::to_double(v->y()));
  // Rounding to doubles leaves split edges within a hair of collinear, and
  // split points within a hair of each other: merge both, judging each
  // vertex by its neighbours as they are after the merges before it (a
  // vertex next to a near-duplicate would otherwise look collinear).
  out = remove_duplicate_vertices(out, 1e-6);
  for (bool merged = true; merged && out.size() > 3;) {
    merged = false;
    for (size_t i = 0; i < out.size() && out.size() > 3;) {
      const Vec2& prev = out[(i + out.size() - 1) % out.size()];
      const Vec2& next = out[(i + 1) % out.size()];
      if (distance_to_segment(out[i], prev, next) <= 1e-6) {
        out.erase(out.begin() + static_cast<long>(i));
        merged = true;
      } else {
        ++i;
      }
    }
  }
  return out;
}

double area(const Region& region) {
  std::list<PolygonWithHoles> parts;
  region.polygons_with_holes(std::back_inserter(parts));
  double total = 0.0;
  for (const PolygonWithHoles& part : parts) {
    total += CGAL::to_double(part.outer_boundary().area());
    for (auto h = part.holes_begin(); h != part.holes_end(); ++h) total -= std::abs(CGAL::to_double(h->area()));
  }
  return total;
}

Region picture_region(const Pattern& pattern, const std::function<Vec2(const Vec2&)>& map) {
  auto mapped = [&](const Polygon2& polygon) {
    if (!map) return from(polygon);
    Polygon2 out;
    for (const Vec2& v : polygon) out.push_back(map(v));
    return from(out);
  };
  Region region;
  for (const ShapePart& part : pattern.parts_mm()) {
    const std::optional<Polygon> outline = mapped(part.outline);
    if (!outline) continue;
    Region shape;
    shape.insert(*outline);
    for (const Polygon2& hole : part.holes)
      if (const std::optional<Polygon> h = mapped(hole)) shape.difference(*h);
    region.join(shape);
  }
  return region;
}

}  // namespace exact

std::vector<Polygon2> intersection(const Polygon2& a, const Polygon2& b) {
  const std::optional<exact::Polygon> ea = exact::from(a), eb = exact::from(b);
  if (!ea || !eb) return {};
  std::list<exact::PolygonWithHoles> parts;
  CGAL::intersection(*ea, *eb, std::back_inserter(parts));
  std::vector<Polygon2> out;
  for (const exact::PolygonWithHoles& part : parts) out.push_back(exact::to_doubles(part.outer_boundary()));
  std::sort(out.begin(), out.end(),
            [](const Polygon2& x, const Polygon2& y) { return std::abs(signed_area(x)) > std::abs(signed_area(y)); });
  return out;
}

}  // namespace popup
