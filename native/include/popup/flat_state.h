// The two flat states. With zero-thickness paper everything lies in z = 0 at
// t = 0 and t = 1; which patch lies on top where is the limit of the nearby
// poses (t -> 0+ and t -> 1-). We take it from the poses a short way into
// the motion: each patch's height there is an affine function over the page,
// so the order of two overlapping patches can change across their overlap
// (V-folds), and is decided point by point. Pieces glued onto a patch of the
// same body lie on the face they are glued to.
#pragma once

#include <cmath>
#include <vector>

#include "popup/mechanism.h"

namespace popup {

enum class FlatState { Untransformed, Transformed };

struct FlatLayout {
  FlatState state = FlatState::Untransformed;
  std::vector<Polygon2> polygons;  // each patch as seen on the page in this state
  std::vector<int> face;           // +1 front up, -1 back up
  // Height of each patch just inside the motion, h(x, y) = c0 + c1 x + c2 y.
  std::vector<Eigen::Vector3d> height;

  // Patches covering a page point, top first.
  std::vector<int> layers_at(const Vec2& point) const;
  // Bounding box [xmin, ymin, xmax, ymax] of all patches in this state.
  Eigen::Vector4d bounds() const;
};

FlatLayout flat_layout(const Mechanism& mechanism, FlatState state);

// Which patch, and which face of it, shows from above at each pixel centre.
struct VisibilityRaster {
  int width = 0, height = 0;
  double mm_per_px = 1.0;
  Vec2 origin_mm = Vec2::Zero();  // page position of the top-left corner (y goes down the rows)
  std::vector<int> patch;         // row-major; -1 where nothing covers the page
  std::vector<signed char> face;  // +1 front, -1 back, 0 nothing

  Vec2 pixel_centre(int x, int y) const {
    return {origin_mm.x() + (x + 0.5) * mm_per_px, origin_mm.y() - (y + 0.5) * mm_per_px};
  }
  int at(int x, int y) const { return patch[static_cast<size_t>(y) * width + x]; }
  // The row-major index of the pixel a page point falls in; -1 outside the raster.
  long index_at(const Vec2& p) const {
    const int col = static_cast<int>(std::floor((p.x() - origin_mm.x()) / mm_per_px));
    const int row = static_cast<int>(std::floor((origin_mm.y() - p.y()) / mm_per_px));
    if (col < 0 || row < 0 || col >= width || row >= height) return -1;
    return static_cast<long>(row) * width + col;
  }
  // Visible area of each patch in mm^2.
  std::vector<double> visible_area(int patch_count) const;
};

// Rasterises the view from above over `bounds` ([xmin, ymin, xmax, ymax];
// the layout's own bounds when empty).
VisibilityRaster visibility(const FlatLayout& layout, double mm_per_px,
                            const Eigen::Vector4d& bounds = Eigen::Vector4d::Zero());

}  // namespace popup
