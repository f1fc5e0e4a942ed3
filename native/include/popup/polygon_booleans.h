// Exact booleans of simple polygons (CGAL's), for the geometry that cannot
// assume convex patches once refinement has cut them.
#pragma once

#include <vector>

#include "popup/geometry.h"

namespace popup {

// The pieces where `a` and `b` overlap, largest first, as counter-clockwise
// outer boundaries (holes filled); empty when they do not overlap or either
// is degenerate.
std::vector<Polygon2> intersection(const Polygon2& a, const Polygon2& b);

}  // namespace popup
