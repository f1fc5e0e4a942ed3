#include "popup/patch_outline.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>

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

// Stretches of a line, as distances from its start.
using Stretches = std::vector<std::pair<double, double>>;

// The stretches of [a, b] that `polygon`'s boundary runs along, merged
// where they meet within `tolerance`.
Stretches along(const Polygon2& polygon, const Vec2& a, const Vec2& b, double tolerance) {
  const double length = (b - a).norm();
  const Vec2 d = (b - a) / length;
  auto off_line = [&](const Vec2& p) { return std::abs(cross(d, p - a)); };
  Stretches pieces;
  for (size_t i = 0; i < polygon.size(); ++i) {
    const Vec2& p = polygon[i];
    const Vec2& q = polygon[(i + 1) % polygon.size()];
    if (off_line(p) > tolerance || off_line(q) > tolerance) continue;
    const double s0 = std::clamp(std::min(d.dot(p - a), d.dot(q - a)), 0.0, length);
    const double s1 = std::clamp(std::max(d.dot(p - a), d.dot(q - a)), 0.0, length);
    if (s1 - s0 > tolerance) pieces.emplace_back(s0, s1);
  }
  std::sort(pieces.begin(), pieces.end());
  Stretches merged;
  for (const auto& piece : pieces)
    if (!merged.empty() && piece.first <= merged.back().second + tolerance)
      merged.back().second = std::max(merged.back().second, piece.second);
    else
      merged.push_back(piece);
  return merged;
}

Stretches common(const Stretches& x, const Stretches& y, double tolerance) {
  Stretches out;
  for (const auto& [x0, x1] : x)
    for (const auto& [y0, y1] : y)
      if (std::min(x1, y1) - std::max(x0, y0) > tolerance) out.emplace_back(std::max(x0, y0), std::min(x1, y1));
  return out;
}

std::string point_text(const Vec2& p) {
  char text[64];
  std::snprintf(text, sizeof text, "(%.2f, %.2f)", p.x(), p.y());
  return text;
}

std::string mm_text(double mm) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f", mm);
  return text;
}

std::string hinge_text(const Hinge& h, int id) {
  return "hinge " + std::to_string(h.id) + " (to patch " + std::to_string(h.patches[0] == id ? h.patches[1] : h.patches[0]) +
         ", from " + point_text(h.line[0]) + " to " + point_text(h.line[1]) + " mm)";
}

}  // namespace

void apply_outlines(Mechanism& mechanism, const Outlines& outlines, double min_hinge_mm, double tolerance_mm) {
  // Outlines as they will be: the replacements over the patches' own.
  auto outline_of = [&](int id) -> const Polygon2& {
    const auto it = outlines.find(id);
    return it != outlines.end() ? it->second : mechanism.patches[static_cast<size_t>(id)].polygon;
  };
  Outlines checked;
  for (const auto& [id, given] : outlines) {
    if (id < 0 || id >= static_cast<int>(mechanism.patches.size()))
      throw Error("outline for patch " + std::to_string(id) + ": the design has no such patch");
    const Patch& patch = mechanism.patches[static_cast<size_t>(id)];
    const std::string name = describe_patch(patch);
    const Polygon2 outline = remove_duplicate_vertices(given, 1e-9);
    if (outline.size() < 3) throw Error(name + ": its outline needs at least 3 distinct vertices");
    if (!is_simple(outline, 1e-9)) throw Error(name + ": its outline crosses itself");
    if (signed_area(outline) <= 0)
      throw Error(name + ": its outline runs clockwise; the front of a patch faces +z, so it must run counter-clockwise");
    // A hinge that crosses the tree's patch (a slide patch's, the
    // pull-tab's) must stay inside it.
    for (const Hinge& h : mechanism.hinges) {
      if (h.patches[0] != id && h.patches[1] != id) continue;
      if (along_boundary(patch.polygon, h.line[0], h.line[1], tolerance_mm)) continue;
      if (!inside_or_on(outline, h.line[0], tolerance_mm) || !inside_or_on(outline, h.line[1], tolerance_mm))
        throw Error(name + ": broken " + hinge_text(h, id) + ": the outline no longer runs over it");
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
    checked[id] = outline;
  }
  // A hinge on the edges of its patches folds where both keep paper along
  // it: one stretch, as long as a working hinge needs (or all of it, when
  // it was shorter). The hinge is that stretch from then on.
  std::vector<Hinge> hinges = mechanism.hinges;
  for (Hinge& h : hinges) {
    const bool replaced = std::any_of(std::begin(h.patches), std::end(h.patches), [&](int p) { return outlines.count(p) > 0; });
    if (!replaced) continue;
    const double length = (h.line[1] - h.line[0]).norm();
    Stretches shared = {{0.0, length}};
    bool on_every_edge = true;
    int blamed = -1;
    for (int p : h.patches) {
      if (p < 0) continue;
      if (!along_boundary(mechanism.patches[static_cast<size_t>(p)].polygon, h.line[0], h.line[1], tolerance_mm)) {
        on_every_edge = false;
        continue;
      }
      shared = common(shared, along(outline_of(p), h.line[0], h.line[1], tolerance_mm), tolerance_mm);
      if (outlines.count(p) && blamed < 0) blamed = p;
    }
    if (blamed < 0) continue;
    const std::string name = describe_patch(mechanism.patches[static_cast<size_t>(blamed)]);
    // One that crosses a patch stays whole: a slide is as wide as its hinge.
    const double least = (on_every_edge ? std::min(min_hinge_mm, length) : length) - tolerance_mm;
    if (shared.size() > 1)
      throw Error(name + ": broken " + hinge_text(h, blamed) + ": the two patches meet along it in " +
                  std::to_string(shared.size()) + " separate stretches; a hinge is one crease");
    const double kept = shared.empty() ? 0.0 : shared.front().second - shared.front().first;
    if (kept < least)
      throw Error(name + ": broken " + hinge_text(h, blamed) + ": the outline" + (on_every_edge ? "s keep " : " keeps ") +
                  mm_text(kept) + " mm of it, and " +
                  (on_every_edge ? "a working hinge needs " + mm_text(std::min(min_hinge_mm, length)) + " mm"
                                 : "it must run along all of it"));
    // Ends within the tolerance of the old ones stay exactly where they were.
    const auto [s0, s1] = shared.front();
    const Vec2 start = h.line[0], end = h.line[1], d = (end - start) / length;
    if (s0 > tolerance_mm) h.line[0] = start + s0 * d;
    if (s1 < length - tolerance_mm) h.line[1] = start + s1 * d;
  }
  for (const auto& [id, outline] : checked) mechanism.patches[static_cast<size_t>(id)].polygon = outline;
  mechanism.hinges = std::move(hinges);
}

}  // namespace popup
