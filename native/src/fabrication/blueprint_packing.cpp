#include "blueprint_packing.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "blueprint_geometry.h"
#include "popup/error.h"

namespace popup::blueprint_detail {

namespace {

// Packing by the pieces' shapes, not their boxes: each sheet is a grid of
// 1 mm cells, a piece marks every cell within half the gap (plus the cell's
// half diagonal) of its paper or caption, and goes where its marks meet
// none already taken. Two pieces whose marks do not meet are at least the
// gap apart: a point halfway between two closer points would lie in a cell
// both mark. The paper has no grain to keep, so a piece may turn to any of
// the angles that lay one of its long outer edges along the sheet's edges.
constexpr double kCellMm = 1.0;
constexpr int kWords = 5;  // 64-cell words in a grid row: 320 columns, the paper's width and padding
constexpr int kMaxCells = 64 * kWords;
using Row = std::array<uint64_t, kWords + 2>;  // two spare words: a row shifted right spills into them

bool marked(const Row& row, int x) { return (row[x >> 6] >> (x & 63)) & 1u; }
void mark(Row& row, int x) { row[x >> 6] |= uint64_t{1} << (x & 63); }

constexpr int kRunRows = 6;
struct RunRow {  // a run of marked cells in a footprint's row
  int row = 0, start = 0, length = 0;
};

struct Footprint {
  Vec2 size = Vec2::Zero();   // the piece's box, mm
  int width = 0, height = 0;  // the same in whole cells
  std::vector<Row> rows;      // height + 2 pad rows, width + 2 pad columns, box corner at (pad, pad)
  std::vector<int> first_word, last_word;  // each row's words that hold marks (last < first: none)
  std::vector<int> order;     // the rows with marks, in the order they are checked (see footprint)
  // The longest runs of marks in bands of its rows: a place is only tried
  // where the sheet is free under them.
  std::array<RunRow, kRunRows> runs{};
  double paper = 0.0;         // mm^2 of paper
};

// The caption above a piece, as a box of paper for the packing.
Polygon2 caption_box(const Piece& piece) {
  const Vec2 at = piece.caption_at;
  const double w = caption_width(piece);
  return {at + Vec2(0, -kCaptionMm), at + Vec2(w, -kCaptionMm), at + Vec2(w, 1.0), at + Vec2(0, 1.0)};
}

// Marks the cells whose centres lie inside a part (scan lines, even-odd) or
// within `reach` of its outline (each edge's capsule).
Footprint footprint(const Piece& piece, double reach, int pad) {
  Footprint f;
  const Vec2 size = piece.bounds.sizes();
  f.size = size;
  f.width = static_cast<int>(std::ceil(size.x() / kCellMm - 1e-9));
  f.height = static_cast<int>(std::ceil(size.y() / kCellMm - 1e-9));
  const int columns = f.width + 2 * pad, rows = f.height + 2 * pad;
  f.rows.assign(rows, Row{});
  std::vector<Polygon2> parts = paper_of(piece);
  for (const Polygon2& part : parts) f.paper += std::abs(signed_area(part));
  parts.push_back(caption_box(piece));
  const Vec2 origin = piece.bounds.min() - Vec2::Constant(pad * kCellMm);
  auto centre = [&](int x, int y) -> Vec2 { return origin + kCellMm * Vec2(x + 0.5, y + 0.5); };
  auto clamp_cell = [](double v, int hi) { return std::clamp(static_cast<int>(std::floor(v / kCellMm)), 0, hi); };
  for (const Polygon2& part : parts) {
    const size_t n = part.size();
    for (int y = 0; y < rows; ++y) {
      const double cy = centre(0, y).y();
      std::vector<double> crossings;
      for (size_t i = 0; i < n; ++i) {
        const Vec2 &a = part[i], &b = part[(i + 1) % n];
        if ((a.y() > cy) != (b.y() > cy)) crossings.push_back(a.x() + (cy - a.y()) * (b.x() - a.x()) / (b.y() - a.y()));
      }
      std::sort(crossings.begin(), crossings.end());
      for (size_t k = 0; k + 1 < crossings.size(); k += 2)
        for (int x = clamp_cell(crossings[k] - origin.x() - 0.5 * kCellMm, columns - 1);
             x <= clamp_cell(crossings[k + 1] - origin.x(), columns - 1); ++x) {
          const double cx = centre(x, y).x();
          if (cx > crossings[k] && cx < crossings[k + 1]) mark(f.rows[y], x);
        }
    }
    for (size_t i = 0; i < n; ++i) {
      const Vec2 &a = part[i], &b = part[(i + 1) % n];
      const Vec2 lo = a.cwiseMin(b) - origin - Vec2::Constant(reach), hi = a.cwiseMax(b) - origin + Vec2::Constant(reach);
      for (int y = clamp_cell(lo.y(), rows - 1); y <= clamp_cell(hi.y(), rows - 1); ++y)
        for (int x = clamp_cell(lo.x(), columns - 1); x <= clamp_cell(hi.x(), columns - 1); ++x)
          if (!marked(f.rows[y], x) && distance_to_segment(centre(x, y), a, b) < reach) mark(f.rows[y], x);
    }
  }
  std::vector<int> counts(rows, 0);
  f.first_word.assign(rows, 0);
  f.last_word.assign(rows, -1);
  for (int y = 0; y < rows; ++y)
    for (int w = 0; w < kWords; ++w) {
      if (!f.rows[y][w]) continue;
      if (f.last_word[y] < 0) f.first_word[y] = w;
      f.last_word[y] = w;
      counts[y] += __builtin_popcountll(f.rows[y][w]);
    }
  // The rows in an order that meets another piece's marks soonest: the
  // most marked, then spread over the footprint (halves, quarters, ...).
  std::vector<int> marked_rows;
  for (int y = 0; y < rows; ++y)
    if (counts[y] > 0) marked_rows.push_back(y);
  if (marked_rows.empty()) return f;
  const size_t densest = static_cast<size_t>(
      std::max_element(marked_rows.begin(), marked_rows.end(), [&](int a, int b) { return counts[a] < counts[b]; }) -
      marked_rows.begin());
  std::vector<bool> listed(marked_rows.size(), false);
  listed[densest] = true;
  f.order.push_back(marked_rows[densest]);
  size_t step = 1;
  while (step < marked_rows.size()) step *= 2;
  for (; step >= 1; step /= 2)
    for (size_t i = 0; i < marked_rows.size(); i += step)
      if (!listed[i]) listed[i] = true, f.order.push_back(marked_rows[i]);
  // The longest run of marks in each band of rows.
  for (int band = 0; band < kRunRows; ++band) {
    RunRow& best = f.runs[band];
    for (int y = band * rows / kRunRows; y < (band + 1) * rows / kRunRows; ++y)
      for (int x = 0, start = 0; x <= columns; ++x) {
        if (x < columns && marked(f.rows[y], x)) continue;
        if (x - start > best.length) best = {y, start, x - start};
        start = x + 1;
      }
  }
  return f;
}

// Bit i of the result is bit i + k of `row`.
Row shifted_down(const Row& row, int k) {
  Row out{};
  const int q = k >> 6, s = k & 63;
  for (int w = 0; w + q < kWords + 2; ++w) {
    out[w] = row[w + q] >> s;
    if (s && w + q + 1 < kWords + 2) out[w] |= row[w + q + 1] << (64 - s);
  }
  return out;
}

// Bit p set where bits p .. p + length - 1 of `row` all are.
Row runs_of(Row row, int length) {
  for (int have = 1; have < length;) {
    const int step = std::min(have, length - have);
    const Row later = shifted_down(row, step);
    for (int w = 0; w < kWords + 2; ++w) row[w] &= later[w];
    have += step;
  }
  return row;
}

// Where on a sheet a piece goes, of the places it fits: nearest the top
// edge then the left, or the reverse, or its bottom edge highest, or the box
// round the sheet's pieces smallest (into a gap of another first).
enum class Placement { TopLeft, LeftTop, LowestBottom, SmallestBox };

struct SheetGrid {
  Vec2 size = Vec2::Zero();  // the printable area, mm
  std::vector<Row> rows;
  double paper = 0.0;        // mm^2 placed on it
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // the box round the pieces' boxes placed on it, cells
  SheetGrid(const Vec2& mm, int pad)
      : size(mm), rows(static_cast<size_t>(std::ceil(mm.y() / kCellMm)) + 2 * pad + 1) {}

  // Row `r` of the footprint moved `x` cells right, word `w` of it.
  static uint64_t shifted(const Footprint& f, int r, int x, int w) {
    const int q = w - (x >> 6), s = x & 63;
    const Row& row = f.rows[r];
    const uint64_t here = q >= 0 && q < kWords ? row[q] << s : 0;
    const uint64_t below = s && q - 1 >= 0 && q - 1 < kWords ? row[q - 1] >> (64 - s) : 0;
    return here | below;
  }
  bool free_at(const Footprint& f, int x, int y) const {
    for (int r : f.order) {
      const Row& sheet = rows[y + r];
      for (int w = f.first_word[r] + (x >> 6); w <= f.last_word[r] + (x >> 6) + 1 && w < kWords + 2; ++w)
        if (sheet[w] & shifted(f, r, x, w)) return false;
    }
    return true;
  }
  // The free place for the footprint that scores lowest by `rule` (below
  // `score` as given), its box inside the printable area (mm: its last cell
  // may stick out of the grid's last).
  bool find(const Footprint& f, Placement rule, int& at_x, int& at_y, long& score) const {
    bool found = false;
    const int last_x = static_cast<int>(std::floor((size.x() - f.size.x() - 1e-7) / kCellMm));
    for (int y = 0; y * kCellMm + f.size.y() <= size.y() - 1e-7; ++y) {
      if (least_score_from(rule, y, f) >= score) break;
      Row candidates;  // bit x: the footprint's longest runs of marks lie on free cells at x
      candidates.fill(~uint64_t{0});
      for (const RunRow& run : f.runs) {
        if (run.length == 0) continue;
        Row open;
        for (int w = 0; w < kWords + 2; ++w) open[w] = ~rows[y + run.row][w];
        const Row starts = shifted_down(runs_of(open, run.length), run.start);
        for (int w = 0; w < kWords + 2; ++w) candidates[w] &= starts[w];
      }
      for (int w = 0; w < kWords + 2 && 64 * w <= last_x; ++w)
        for (uint64_t bits = candidates[w]; bits; bits &= bits - 1) {
          const int x = 64 * w + __builtin_ctzll(bits);
          if (x > last_x || (rule == Placement::LeftTop && x * kRow >= score)) break;
          const long here = scored(rule, x, y, f);
          if (here >= score || !free_at(f, x, y)) continue;
          at_x = x, at_y = y, score = here, found = true;
        }
    }
    return found;
  }
  static constexpr long kRow = 1000;  // more than a sheet's columns
  // No place in row `y` or below scores less: the rows past the best place
  // found need no look.
  long least_score_from(Placement rule, int y, const Footprint& f) const {
    switch (rule) {
      case Placement::TopLeft: return y * kRow;
      case Placement::LeftTop: return 0;
      case Placement::LowestBottom: return (y + f.height) * kRow;
      case Placement::SmallestBox: break;
    }
    if (empty()) return 0;
    const long w = std::max(x1 - x0, f.width), h = std::max(y1, y + f.height) - std::min(y0, y);
    return y >= y0 ? w * h * kRow : 0;
  }
  long scored(Placement rule, int x, int y, const Footprint& f) const {
    switch (rule) {
      case Placement::TopLeft: return y * kRow + x;
      case Placement::LeftTop: return x * kRow + y;
      case Placement::LowestBottom: return (y + f.height) * kRow + x;
      case Placement::SmallestBox: break;
    }
    if (empty()) return static_cast<long>(f.width) * f.height * kRow + y + x;
    const long w = std::max(x1, x + f.width) - std::min(x0, x), h = std::max(y1, y + f.height) - std::min(y0, y);
    return w * h * kRow + y + x;
  }
  bool empty() const { return x1 <= x0; }
  void take(const Footprint& f, int x, int y) {
    for (int r : f.order)
      for (int w = f.first_word[r] + (x >> 6); w <= f.last_word[r] + (x >> 6) + 1 && w < kWords + 2; ++w)
        rows[y + r][w] |= shifted(f, r, x, w);
    paper += f.paper;
    if (empty()) x0 = x, y0 = y, x1 = x + f.width, y1 = y + f.height;
    x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x + f.width), y1 = std::max(y1, y + f.height);
  }
};

// The turns a piece is tried at: its own (its smallest box) and each
// quarter turn of it, and those laying its 3 longest outer edges along the
// sheet's edges (the first `coarse` of them); then every kFineTurnDeg, for
// the packings that try more (a long diagonal piece may fit across).
constexpr double kFineTurnDeg = 30.0;  // finer turns packed no fewer sheets on the bench, at twice the time
constexpr size_t kLongEdges = 3;

std::vector<double> turns_of(const Piece& piece, size_t& coarse) {
  std::vector<double> angles;
  auto add = [&](double a) {
    for (int quarter = 0; quarter < 4; ++quarter) {
      const double turn = std::remainder(a + quarter * 0.5 * kPi, 2 * kPi);
      bool known = false;
      for (double b : angles) known = known || std::abs(std::remainder(turn - b, 2 * kPi)) < deg2rad(1.0);
      if (!known) angles.push_back(turn);
    }
  };
  add(0.0);
  const Polygon2 hull = convex_hull(points_of(piece));
  std::vector<Vec2> sides;
  for (size_t i = 0; i < hull.size(); ++i) sides.push_back(hull[(i + 1) % hull.size()] - hull[i]);
  std::sort(sides.begin(), sides.end(), [](const Vec2& a, const Vec2& b) { return a.norm() > b.norm(); });
  for (size_t i = 0; i < sides.size() && i < kLongEdges; ++i) add(-std::atan2(sides[i].y(), sides[i].x()));
  coarse = angles.size();
  for (double a = kFineTurnDeg; a < 90.0 - 1e-9; a += kFineTurnDeg) add(deg2rad(a));
  return angles;
}

struct Turned {
  Piece piece;
  Footprint print;
};

// A piece at each of its turns that fit a sheet; the packings that try few
// turns try the first `coarse`.
struct TurnedPiece {
  std::vector<Turned> turns;
  size_t coarse = 0;
};

struct Spot {
  int sheet = -1, turn = -1, x = 0, y = 0;
};

// One greedy packing: where each piece went, and the sheets.
struct Packing {
  std::vector<SheetGrid> grids;
  std::vector<Spot> where;
  size_t stuck = 0;  // the position in the order of the first piece left out (all placed: the order's size)
  bool complete() const { return stuck == where.size(); }
  // Fewer sheets, then the last one emptiest (the others the fuller).
  bool better_than(const Packing& other) const {
    if (complete() != other.complete()) return complete();
    if (grids.size() != other.grids.size()) return grids.size() < other.grids.size();
    return grids.back().paper < other.grids.back().paper - 1e-6;
  }
};

// The place on `grid` that `rule` puts first, over the piece's turns.
bool best_spot(const TurnedPiece& piece, bool all_turns, const SheetGrid& grid, Placement rule, Spot& spot) {
  int best = -1, x = 0, y = 0;
  long score = std::numeric_limits<long>::max();
  for (size_t k = 0; k < (all_turns ? piece.turns.size() : piece.coarse); ++k)
    if (grid.find(piece.turns[k].print, rule, x, y, score)) best = static_cast<int>(k);
  if (best < 0) return false;
  spot.turn = best, spot.x = x, spot.y = y;
  return true;
}

// The pieces in `order` onto sheets: each onto the first sheet it fits, at
// the turn (of its coarse ones, or all) and place `rule` puts first; given
// up at the first piece that would need more than `most_sheets`.
Packing place(const std::vector<TurnedPiece>& turned, bool all_turns, const std::vector<size_t>& order,
              Placement rule, const Vec2& area, int pad, size_t most_sheets) {
  Packing out;
  out.where.assign(turned.size(), Spot{});
  for (out.stuck = 0; out.stuck < order.size(); ++out.stuck) {
    const size_t index = order[out.stuck];
    const TurnedPiece& piece = turned[index];
    bool placed = false;
    for (size_t sheet = 0; sheet <= out.grids.size() && !placed; ++sheet) {
      if (sheet == out.grids.size()) {
        if (out.grids.size() == most_sheets) return out;
        out.grids.emplace_back(area, pad);
      }
      Spot spot;
      if (!best_spot(piece, all_turns, out.grids[sheet], rule, spot)) {
        if (out.grids[sheet].paper == 0.0)
          throw Error("blueprint: piece " + std::to_string(piece.turns.front().piece.part) + " does not fit an empty sheet");
        continue;
      }
      spot.sheet = static_cast<int>(sheet);
      out.grids[sheet].take(piece.turns[static_cast<size_t>(spot.turn)].print, spot.x, spot.y);
      out.where[index] = spot;
      placed = true;
    }
  }
  return out;
}

constexpr Placement kRules[] = {Placement::TopLeft, Placement::LeftTop, Placement::LowestBottom, Placement::SmallestBox};

// The pieces on `sheet`, the most paper first.
std::vector<size_t> pieces_on(const Packing& packing, const std::vector<TurnedPiece>& turned, size_t sheet) {
  std::vector<size_t> out;
  for (size_t i = 0; i < packing.where.size(); ++i)
    if (packing.where[i].sheet == static_cast<int>(sheet)) out.push_back(i);
  std::stable_sort(out.begin(), out.end(), [&](size_t a, size_t b) {
    return turned[a].turns.front().print.paper > turned[b].turns.front().print.paper;
  });
  return out;
}

// `sheet` drawn again from its pieces but `gone` (taken off: unplaced).
void redraw(Packing& packing, const std::vector<TurnedPiece>& turned, const Vec2& area, int pad, size_t sheet,
            const std::vector<size_t>& gone) {
  for (size_t i : gone) packing.where[i].sheet = -1;
  SheetGrid grid(area, pad);
  for (size_t i = 0; i < packing.where.size(); ++i) {
    const Spot& spot = packing.where[i];
    if (spot.sheet == static_cast<int>(sheet)) grid.take(turned[i].turns[static_cast<size_t>(spot.turn)].print, spot.x, spot.y);
  }
  packing.grids[sheet] = std::move(grid);
}

bool put(Packing& packing, const std::vector<TurnedPiece>& turned, size_t index, size_t sheet,
         Placement rule) {
  Spot spot;
  if (!best_spot(turned[index], true, packing.grids[sheet], rule, spot)) return false;
  spot.sheet = static_cast<int>(sheet);
  packing.grids[sheet].take(turned[index].turns[static_cast<size_t>(spot.turn)].print, spot.x, spot.y);
  packing.where[index] = spot;
  return true;
}

// Piece `moving` from the last sheet onto `host`, once `room` (pieces of
// `host`) are off it; they then go onto the first sheet they fit, the last
// included. Kept when the last sheet ends with less paper.
bool move_off_last(const std::vector<TurnedPiece>& turned, const Vec2& area, int pad, size_t moving,
                   size_t host, const std::vector<size_t>& room, Packing& packing) {
  const size_t last = packing.grids.size() - 1;
  for (Placement rule : kRules) {
    Packing trial = packing;
    redraw(trial, turned, area, pad, last, {moving});
    redraw(trial, turned, area, pad, host, room);
    if (!put(trial, turned, moving, host, rule)) continue;
    bool placed = true;
    for (size_t i = 0; i < room.size() && placed; ++i) {
      placed = false;
      for (size_t sheet = 0; sheet <= last && !placed; ++sheet) placed = put(trial, turned, room[i], sheet, rule);
    }
    if (!placed || trial.grids[last].paper >= packing.grids[last].paper - 1e-6) continue;
    if (trial.grids[last].paper == 0.0) trial.grids.pop_back();
    packing = std::move(trial);
    return true;
  }
  return false;
}

// A local search on the best greedy packing: each piece on the last sheet
// is tried on every earlier sheet, as it is or with up to kMostMadeRoom of
// that sheet's pieces moved elsewhere to make room, until no move leaves the last
// sheet with less paper. A last sheet emptied is one sheet fewer; else it
// is at least the emptiest, and the others the fuller.
constexpr size_t kMostMadeRoom = 1;  // two took up to 7 s a design on the bench for little more

void empty_last_sheet(const std::vector<TurnedPiece>& turned, const Vec2& area, int pad, Packing& packing) {
  for (bool moved = true; moved && packing.grids.size() > 1;) {
    moved = false;
    const size_t last = packing.grids.size() - 1;
    for (size_t moving : pieces_on(packing, turned, last)) {
      for (size_t host = 0; host < last && !moved; ++host) {
        const std::vector<size_t> on_host = pieces_on(packing, turned, host);
        std::vector<std::vector<size_t>> rooms{{}};
        for (size_t a = 0; a < on_host.size(); ++a) rooms.push_back({on_host[a]});
        if (kMostMadeRoom >= 2)
          for (size_t a = 0; a < on_host.size(); ++a)
            for (size_t b = a + 1; b < on_host.size(); ++b) rooms.push_back({on_host[a], on_host[b]});
        for (const std::vector<size_t>& room : rooms)
          if ((moved = move_off_last(turned, area, pad, moving, host, room, packing))) break;
      }
      if (moved) break;
    }
  }
}

}  // namespace

std::vector<BlueprintPage> pack(const std::vector<Piece>& pieces, const Eigen::AlignedBox2d& area, double gap) {
  const double reach = 0.5 * gap + 0.5 * std::sqrt(2.0) * kCellMm;
  const int pad = static_cast<int>(std::ceil(reach / kCellMm)) + 1;
  if (std::ceil(area.sizes().x() / kCellMm) + 2 * pad + 1 > kMaxCells)
    throw Error("blueprint: the paper is too wide to pack");
  // Every piece at every turn that fits a sheet.
  std::vector<TurnedPiece> turned(pieces.size());
  for (size_t i = 0; i < pieces.size(); ++i) {
    size_t coarse = 0;
    const std::vector<double> angles = turns_of(pieces[i], coarse);
    for (size_t k = 0; k < angles.size(); ++k) {
      Piece turn = pieces[i];
      transform(turn, rotation(angles[k]));
      settle(turn);
      const Vec2 size = turn.bounds.sizes();
      if (size.x() > area.sizes().x() - 1e-7 || size.y() > area.sizes().y() - 1e-7) continue;
      Footprint print = footprint(turn, reach, pad);
      turned[i].turns.push_back({std::move(turn), std::move(print)});
      if (k < coarse) turned[i].coarse = turned[i].turns.size();
    }
    if (turned[i].turns.empty())
      throw Error("blueprint: piece " + std::to_string(pieces[i].part) + " does not fit an empty sheet");
    if (turned[i].coarse == 0) turned[i].coarse = turned[i].turns.size();  // only a fine turn fits
  }

  // Greedy packings, each from one order (largest first, by three measures
  // of large), one rule of placement and the coarse or all turns (more
  // turns do not always pack better: greedy, a piece placed well may leave
  // the next worse room): the best is where the local search starts.
  auto by = [&](auto measure) {
    std::vector<size_t> order(pieces.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return measure(a) > measure(b) + 1e-9; });
    return order;
  };
  const std::vector<std::vector<size_t>> orders{by([&](size_t i) { return turned[i].turns.front().print.paper; }),
                                                by([&](size_t i) { return pieces[i].bounds.volume(); }),
                                                by([&](size_t i) { return pieces[i].bounds.sizes().maxCoeff(); })};
  Packing best;
  for (bool all_turns : {false, true})
    for (Placement rule : kRules)
      for (const std::vector<size_t>& order : orders) {
        Packing trial = place(turned, all_turns, order, rule, area.sizes(), pad,
                              best.grids.empty() ? pieces.size() : best.grids.size());
        if (best.grids.empty() || trial.better_than(best)) best = std::move(trial);
      }
  empty_last_sheet(turned, area.sizes(), pad, best);

  std::vector<BlueprintPage> pages(best.grids.size());
  for (size_t i = 0; i < pieces.size(); ++i) {
    const Spot& spot = best.where[i];
    Piece fitted = turned[i].turns[static_cast<size_t>(spot.turn)].piece;
    const Vec2 at = area.min() + kCellMm * Vec2(spot.x, spot.y) - fitted.bounds.min();
    transform(fitted, translation(at));
    fitted.bounds = Eigen::AlignedBox2d(fitted.bounds.min() + at, fitted.bounds.max() + at);
    pages[static_cast<size_t>(spot.sheet)].pieces.push_back(fitted);
  }
  for (BlueprintPage& page : pages)
    std::sort(page.pieces.begin(), page.pieces.end(), [](const Piece& a, const Piece& b) { return a.part < b.part; });
  return pages;
}

}  // namespace popup::blueprint_detail
