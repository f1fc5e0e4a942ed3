// CGAL's exact polygons and the conversions to and from ours; private to
// the sources that do booleans (refinement, polygon_booleans).
#pragma once

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_set_2.h>

#include <functional>
#include <optional>

#include "popup/geometry.h"
#include "popup/pattern.h"

namespace popup::exact {

using Kernel = CGAL::Exact_predicates_exact_constructions_kernel;
using Polygon = CGAL::Polygon_2<Kernel>;
using PolygonWithHoles = CGAL::Polygon_with_holes_2<Kernel>;
using Region = CGAL::Polygon_set_2<Kernel>;

// A simple polygon, counter-clockwise, or nothing (CGAL's booleans require
// simple input; a degenerate one is left out).
std::optional<Polygon> from(const Polygon2& polygon);
// Back to doubles, with the collinear runs that splitting edges leaves merged.
Polygon2 to_doubles(const Polygon& polygon);

// Area of a region (outer boundaries less holes), in the units of its points.
double area(const Region& region);
// A picture's shape (outline less holes) on the page, each point mapped by
// `map` when one is given (page -> a patch's flat frame, say).
Region picture_region(const Pattern& pattern, const std::function<Vec2(const Vec2&)>& map = {});

}  // namespace popup::exact
