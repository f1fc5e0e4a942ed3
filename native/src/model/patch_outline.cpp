#include "popup/patch_outline.h"

#include <cmath>
#include <cstdio>

#include "popup/error.h"

namespace popup {

namespace {

// A segment runs along a boundary when points all along it lie on it.
bool along_boundary(const Polygon2& polygon, const Vec2& a, const Vec2& b, double tolerance) {
  constexpr int kSamples = 16;
  for (int k = 0; k <= kSamples; ++k)
    if (distance_to_boundary(polygon, a + (b - a) * (static_cast<double>(k) / kSamples)) > tolerance) return false;
  return true;
}

std::string point_text(const Vec2& p) {
  char text[64];
  std::snprintf(text, sizeof text, "(%.2f, %.2f)", p.x(), p.y());
  return text;
}

}  // namespace

void apply_outlines(Mechanism& mechanism, const Outlines& outlines, double tolerance_mm) {
  for (const auto& [id, given] : outlines) {
    if (id < 0 || id >= static_cast<int>(mechanism.patches.size()))
      throw Error("outline for patch " + std::to_string(id) + ": the design has no such patch");
    Patch& patch = mechanism.patches[static_cast<size_t>(id)];
    const std::string name = describe_patch(patch);
    const Polygon2 outline = remove_duplicate_vertices(given, 1e-9);
    if (outline.size() < 3) throw Error(name + ": its outline needs at least 3 distinct vertices");
    if (!is_simple(outline, 1e-9)) throw Error(name + ": its outline crosses itself");
    if (signed_area(outline) <= 0)
      throw Error(name + ": its outline runs clockwise; the front of a patch faces +z, so it must run counter-clockwise");
    // A hinge on the edge of the tree's patch must stay on the edge (the
    // paper folds there); one inside it (a slide patch's, the pull-tab's)
    // must stay inside.
    for (const Hinge& h : mechanism.hinges) {
      if (h.patches[0] != id && h.patches[1] != id) continue;
      const bool on_edge = along_boundary(patch.polygon, h.line[0], h.line[1], tolerance_mm);
      const bool kept = on_edge ? along_boundary(outline, h.line[0], h.line[1], tolerance_mm)
                                : inside_or_on(outline, h.line[0], tolerance_mm) && inside_or_on(outline, h.line[1], tolerance_mm);
      if (!kept)
        throw Error(name + ": broken hinge " + std::to_string(h.id) + " (to patch " +
                    std::to_string(h.patches[0] == id ? h.patches[1] : h.patches[0]) + ", from " +
                    point_text(h.line[0]) + " to " + point_text(h.line[1]) + " mm): the outline no longer runs " +
                    (on_edge ? "along it" : "over it"));
    }
    for (const Slit& s : mechanism.slits) {
      if (s.patch != id) continue;
      for (int k = 0; k <= 8; ++k) {
        const Vec2 q = s.line[0] + (s.line[1] - s.line[0]) * (k / 8.0);
        if (!inside_or_on(outline, q, tolerance_mm))
          throw Error(name + ": the slit for patch " + std::to_string(s.slide_patch) + " no longer lies inside its outline (at " +
                      point_text(q) + " mm)");
      }
    }
    patch.polygon = outline;
  }
}

}  // namespace popup
