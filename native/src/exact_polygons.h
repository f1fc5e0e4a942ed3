// CGAL's exact polygons and the conversions to and from ours; private to
// the sources that do booleans (refinement, polygon_booleans).
#pragma once

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_set_2.h>

#include <optional>

#include "popup/geometry.h"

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

}  // namespace popup::exact
