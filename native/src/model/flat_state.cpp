#include "popup/flat_state.h"

#include <algorithm>
#include <cmath>

#include "popup/error.h"
#include "popup/motion.h"

namespace popup {

namespace {

// How far into the motion the stacking is read, and the height step that
// separates a glued piece from the face it is glued to. The step is far
// below the heights the motion produces there and far above rounding.
constexpr double kNearFlat = 1e-4;
constexpr double kGlueStep = 1e-9;

// How far a glued piece sits from its body's plane, towards the front: its
// host's offset and half a step more per level, so that a piece glued on a
// glued piece stays between that piece and what it is glued on.
double glue_offset(const Mechanism& m, int patch) {
  double offset = 0.0, step = kGlueStep;
  std::vector<int> chain;
  for (int p = patch; p >= 0 && m.patches[p].glued_to >= 0 && chain.size() < m.patches.size(); p = m.patches[p].glued_to)
    chain.push_back(p);
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
    offset += step * m.patches[*it].glued_side;
    step *= 0.5;
  }
  return offset;
}

}  // namespace

FlatLayout flat_layout(const Mechanism& m, FlatState state) {
  FlatLayout layout;
  layout.state = state;
  const bool transformed = state == FlatState::Transformed;
  const std::vector<Pose> end = body_poses(m, transformed ? 1.0 : 0.0);
  const std::vector<Pose> near = body_poses(m, transformed ? 1.0 - kNearFlat : kNearFlat);
  for (const Patch& patch : m.patches) {
    Polygon2 polygon;
    for (const Vec2& v : patch.polygon) {
      const Vec3 p = end[patch.body] * lift(v);
      polygon.emplace_back(p.x(), p.y());
    }
    layout.polygons.push_back(std::move(polygon));
    const Vec3 normal = near[patch.body].linear() * Vec3::UnitZ();
    layout.face.push_back(end[patch.body].linear()(2, 2) >= 0 ? 1 : -1);
    // The patch's plane near the flat state, as a height over the page.
    const Vec3 point = near[patch.body] * lift(patch.polygon[0]);
    const double glue = glue_offset(m, patch.id) * (normal.z() >= 0 ? 1.0 : -1.0);
    const double nz = normal.z();
    layout.height.emplace_back(point.z() + (normal.x() * point.x() + normal.y() * point.y()) / nz + glue,
                               -normal.x() / nz, -normal.y() / nz);
  }
  return layout;
}

std::vector<int> FlatLayout::layers_at(const Vec2& point) const {
  std::vector<std::pair<double, int>> found;
  for (size_t i = 0; i < polygons.size(); ++i) {
    if (!contains(polygons[i], point)) continue;
    const Eigen::Vector3d& h = height[i];
    found.emplace_back(h[0] + h[1] * point.x() + h[2] * point.y(), static_cast<int>(i));
  }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  std::vector<int> out;
  for (const auto& f : found) out.push_back(f.second);
  return out;
}

Eigen::Vector4d FlatLayout::bounds() const {
  Eigen::Vector4d b(1e300, 1e300, -1e300, -1e300);
  for (const Polygon2& polygon : polygons)
    for (const Vec2& v : polygon) {
      b[0] = std::min(b[0], v.x());
      b[1] = std::min(b[1], v.y());
      b[2] = std::max(b[2], v.x());
      b[3] = std::max(b[3], v.y());
    }
  return b;
}

VisibilityRaster visibility(const FlatLayout& layout, double mm_per_px, const Eigen::Vector4d& bounds_in) {
  if (!(mm_per_px > 0)) throw Error("raster resolution must be a positive number of mm per pixel");
  const Eigen::Vector4d bounds = bounds_in.isZero() ? layout.bounds() : bounds_in;
  VisibilityRaster r;
  r.mm_per_px = mm_per_px;
  r.origin_mm = Vec2(bounds[0], bounds[3]);
  const double w = std::ceil((bounds[2] - bounds[0]) / mm_per_px), h = std::ceil((bounds[3] - bounds[1]) / mm_per_px);
  if (w * h > 64e6) throw Error("visibility raster would have over 64 million pixels: use a coarser resolution");
  r.width = std::max(1, static_cast<int>(w));
  r.height = std::max(1, static_cast<int>(h));
  r.patch.assign(static_cast<size_t>(r.width) * r.height, -1);
  r.face.assign(r.patch.size(), 0);
  std::vector<double> top(r.patch.size(), -1e300);
  std::vector<double> crossings;
  // Scanlines through pixel centres, even-odd spans per patch, a z-buffer
  // of the heights just inside the motion.
  for (size_t i = 0; i < layout.polygons.size(); ++i) {
    const Polygon2& polygon = layout.polygons[i];
    const Eigen::Vector3d& hp = layout.height[i];
    double y0 = 1e300, y1 = -1e300;
    for (const Vec2& v : polygon) y0 = std::min(y0, v.y()), y1 = std::max(y1, v.y());
    const int row0 = std::max(0, static_cast<int>(std::floor((r.origin_mm.y() - y1) / mm_per_px)));
    const int row1 = std::min(r.height - 1, static_cast<int>(std::ceil((r.origin_mm.y() - y0) / mm_per_px)));
    for (int row = row0; row <= row1; ++row) {
      const double y = r.origin_mm.y() - (row + 0.5) * mm_per_px;
      crossings.clear();
      for (size_t k = 0, j = polygon.size() - 1; k < polygon.size(); j = k++) {
        const Vec2& a = polygon[k];
        const Vec2& b = polygon[j];
        if ((a.y() > y) != (b.y() > y)) crossings.push_back(a.x() + (y - a.y()) * (b.x() - a.x()) / (b.y() - a.y()));
      }
      std::sort(crossings.begin(), crossings.end());
      for (size_t c = 0; c + 1 < crossings.size(); c += 2) {
        // Pixel centres x_c = origin + (col + 0.5) * mm_per_px inside [left, right).
        const int col0 = std::max(0, static_cast<int>(std::ceil((crossings[c] - r.origin_mm.x()) / mm_per_px - 0.5)));
        const int col1 =
            std::min(r.width - 1, static_cast<int>(std::ceil((crossings[c + 1] - r.origin_mm.x()) / mm_per_px - 0.5)) - 1);
        for (int col = col0; col <= col1; ++col) {
          const double x = r.origin_mm.x() + (col + 0.5) * mm_per_px;
          const double z = hp[0] + hp[1] * x + hp[2] * y;
          const size_t k = static_cast<size_t>(row) * r.width + col;
          if (z > top[k]) {
            top[k] = z;
            r.patch[k] = static_cast<int>(i);
            r.face[k] = static_cast<signed char>(layout.face[i]);
          }
        }
      }
    }
  }
  return r;
}

std::vector<double> VisibilityRaster::visible_area(int patch_count) const {
  std::vector<double> area(static_cast<size_t>(patch_count), 0.0);
  for (int p : patch)
    if (p >= 0 && p < patch_count) area[p] += mm_per_px * mm_per_px;
  return area;
}

}  // namespace popup
