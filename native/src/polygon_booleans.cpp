#include "popup/polygon_booleans.h"

#include <algorithm>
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
  // Rounding to doubles keeps split edges within a hair of collinear.
  Polygon2 merged;
  for (size_t i = 0; i < out.size(); ++i) {
    const Vec2& prev = merged.empty() ? out.back() : merged.back();
    const Vec2& next = out[(i + 1) % out.size()];
    if (distance_to_segment(out[i], prev, next) > 1e-6) merged.push_back(out[i]);
  }
  return remove_duplicate_vertices(merged, 1e-9);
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
