#include "blueprint_packing.h"

#include <algorithm>
#include <bitset>
#include <cmath>

#include "blueprint_geometry.h"
#include "popup/error.h"

namespace popup::blueprint_detail {

namespace {

// Packing by the pieces' shapes, not their boxes: each sheet is a grid of
// 1 mm cells, a piece marks every cell within half the gap (plus the cell's
// half diagonal) of its paper or caption, and goes where its marks meet
// none already taken, at any quarter turn, nearest the sheet's top-left
// corner. Two pieces whose marks do not meet are at least the gap apart:
// a point halfway between two closer points would lie in a cell both mark.
constexpr double kCellMm = 1.0;
constexpr int kMaxCells = 320;  // columns of a sheet grid (paper width plus padding)
using CellRow = std::bitset<kMaxCells>;

struct Footprint {
  Vec2 size = Vec2::Zero();   // the piece's box, mm
  int width = 0, height = 0;  // the same in whole cells
  std::vector<CellRow> rows;  // height + 2 pad rows, width + 2 pad columns, box corner at (pad, pad)
};

// The caption above a piece, as a box of paper for the packing.
Polygon2 caption_box(const Piece& piece) {
  const Vec2 at = piece.caption_at;
  const double w = caption_width(piece);
  return {at + Vec2(0, -kCaptionMm), at + Vec2(w, -kCaptionMm), at + Vec2(w, 1.0), at + Vec2(0, 1.0)};
}

Footprint footprint(const Piece& piece, double reach, int pad) {
  Footprint f;
  const Vec2 size = piece.bounds.sizes();
  f.size = size;
  f.width = static_cast<int>(std::ceil(size.x() / kCellMm - 1e-9));
  f.height = static_cast<int>(std::ceil(size.y() / kCellMm - 1e-9));
  f.rows.assign(f.height + 2 * pad, CellRow());
  std::vector<Polygon2> parts = paper_of(piece);
  parts.push_back(caption_box(piece));
  const Vec2 origin = piece.bounds.min();
  for (const Polygon2& part : parts) {
    Eigen::AlignedBox2d box;
    for (const Vec2& v : part) box.extend(v - origin);
    const int x0 = std::max(0, static_cast<int>(std::floor((box.min().x() - reach) / kCellMm)) + pad);
    const int x1 = std::min(f.width + 2 * pad - 1, static_cast<int>(std::ceil((box.max().x() + reach) / kCellMm)) + pad);
    const int y0 = std::max(0, static_cast<int>(std::floor((box.min().y() - reach) / kCellMm)) + pad);
    const int y1 = std::min(f.height + 2 * pad - 1, static_cast<int>(std::ceil((box.max().y() + reach) / kCellMm)) + pad);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        if (f.rows[y][x]) continue;
        const Vec2 centre = origin + kCellMm * Vec2(x - pad + 0.5, y - pad + 0.5);
        if (contains(part, centre) || distance_to_boundary(part, centre) < reach) f.rows[y].set(x);
      }
  }
  return f;
}

struct SheetGrid {
  Vec2 size = Vec2::Zero();   // the printable area, mm
  int width = 0, height = 0, pad = 0;
  std::vector<CellRow> rows;
  SheetGrid(const Vec2& mm, int p)
      : size(mm), width(static_cast<int>(std::ceil(mm.x() / kCellMm))), height(static_cast<int>(std::ceil(mm.y() / kCellMm))),
        pad(p), rows(height + 2 * p + 1) {}

  bool free_at(const Footprint& f, int x, int y) const {
    for (size_t r = 0; r < f.rows.size(); ++r)
      if ((rows[y + r] & (f.rows[r] << x)).any()) return false;
    return true;
  }
  // The free place nearest the top-left corner (rows first), or false.
  bool find(const Footprint& f, int& at_x, int& at_y) const {
    // The piece's box inside the printable area (mm; its last cell may stick out of the grid's last).
    for (int y = 0; y * kCellMm + f.size.y() <= size.y() - 1e-7; ++y)
      for (int x = 0; x * kCellMm + f.size.x() <= size.x() - 1e-7; ++x)
        if (free_at(f, x, y)) {
          at_x = x, at_y = y;
          return true;
        }
    return false;
  }
  void take(const Footprint& f, int x, int y) {
    for (size_t r = 0; r < f.rows.size(); ++r) rows[y + r] |= f.rows[r] << x;
  }
};

}  // namespace

std::vector<BlueprintPage> pack(std::vector<Piece> pieces, const Eigen::AlignedBox2d& area, double gap) {
  const double reach = 0.5 * gap + 0.5 * std::sqrt(2.0) * kCellMm;
  const int pad = static_cast<int>(std::ceil(reach / kCellMm)) + 1;
  if (std::ceil(area.sizes().x() / kCellMm) + 2 * pad + 1 > kMaxCells)
    throw Error("blueprint: the paper is too wide to pack");
  std::stable_sort(pieces.begin(), pieces.end(),
                   [](const Piece& a, const Piece& b) { return a.bounds.volume() > b.bounds.volume() + 1e-9; });
  std::vector<BlueprintPage> pages;
  std::vector<SheetGrid> grids;
  for (const Piece& piece : pieces) {
    // The piece as oriented (its smallest box), and turned by each further quarter.
    std::vector<Piece> turns{piece};
    for (int k = 1; k < 4; ++k) {
      Piece turned = turns.back();
      transform(turned, rotation(0.5 * kPi));
      settle(turned);
      turns.push_back(turned);
    }
    std::vector<Footprint> prints;
    for (const Piece& t : turns) prints.push_back(footprint(t, reach, pad));
    bool placed = false;
    for (size_t page = 0; page <= grids.size() && !placed; ++page) {
      if (page == grids.size()) {
        grids.emplace_back(area.sizes(), pad);
        pages.emplace_back();
      }
      int best = -1, best_x = 0, best_y = 0;
      for (size_t k = 0; k < turns.size(); ++k) {
        int x = 0, y = 0;
        if (!grids[page].find(prints[k], x, y)) continue;
        if (best < 0 || std::make_pair(y, x) < std::make_pair(best_y, best_x)) best = static_cast<int>(k), best_x = x, best_y = y;
      }
      if (best < 0) {
        if (page + 1 == grids.size() && pages[page].pieces.empty())
          throw Error("blueprint: piece " + std::to_string(piece.part) + " does not fit an empty sheet");
        continue;
      }
      grids[page].take(prints[best], best_x, best_y);
      Piece fitted = turns[best];
      const Vec2 at = area.min() + kCellMm * Vec2(best_x, best_y) - fitted.bounds.min();
      transform(fitted, translation(at));
      fitted.bounds = Eigen::AlignedBox2d(fitted.bounds.min() + at, fitted.bounds.max() + at);
      pages[page].pieces.push_back(fitted);
      placed = true;
    }
  }
  for (BlueprintPage& page : pages)
    std::sort(page.pieces.begin(), page.pieces.end(), [](const Piece& a, const Piece& b) { return a.part < b.part; });
  return pages;
}

}  // namespace popup::blueprint_detail
