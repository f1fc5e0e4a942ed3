#include "blueprint_pieces.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "blueprint_geometry.h"
#include "popup/error.h"

namespace popup::blueprint_detail {

namespace {

constexpr double kTouchMm = 0.05;  // an outline this near itself touches: the knife cannot pass between
constexpr int kSingle = -1;  // build_piece: front only (the ground)
constexpr int kApart = -2;   // build_piece: front and reverse side by side, apart
constexpr int kDuplex = -3;  // build_piece: one layer, its reverse on the sheet's other side

// Two points well apart inside a patch: crosses there on its front and its
// reverse, printed apart, pierced and laid on each other, line the two up.
std::vector<Vec2> registration_points(const Polygon2& polygon) {
  std::vector<Vec2> centres;
  for (const std::array<int, 3>& t : triangulate(polygon))
    centres.push_back((polygon[t[0]] + polygon[t[1]] + polygon[t[2]]) / 3.0);
  std::vector<Vec2> best{centres.front(), centres.front()};
  for (const Vec2& a : centres)
    for (const Vec2& b : centres)
      if ((a - b).norm() > (best[0] - best[1]).norm()) best = {a, b};
  return best;
}

template <typename Half>
GlueMark mark(const std::string& label, const Polygon2& region, int face, int from_part, const Half& half, bool two_sided,
              bool own, bool duplex) {
  GlueMark g;
  g.label = label;
  g.own = own;
  g.side = duplex ? face : 1;
  g.outline = mapped(half(face), region);
  g.from_part = from_part;
  g.underneath = face < 0 && !two_sided && !duplex;
  return g;
}

// A cut through both layers: drawn on both halves, which meet when folded.
template <typename Half>
void add_slit(Piece& piece, const Segment& flat, int slide_patch, double needed, const Half& half, bool two_sided,
              const std::string& tab_label = "") {
  for (int face : {1, -1}) {
    if (face < 0 && !two_sided) break;
    piece.slits.push_back({mapped(half(face), flat), slide_patch, needed, tab_label});
  }
}

// The narrowest place of a polygon between two edges that face each other
// (not at a corner, where two edges meet): across paper, a strip; across
// the air between two parts of the outline, a notch.
struct Narrowest {
  double strip = 1e300, notch = 1e300;
  Vec2 strip_at = Vec2::Zero(), notch_at = Vec2::Zero();  // midway across
};

Narrowest narrowest_places(const Polygon2& polygon) {
  const size_t n = polygon.size();
  Narrowest out;
  auto across = [&](const Vec2& p, const Vec2& a, const Vec2& b) {
    const Vec2 e = b - a;
    const Vec2 foot = a + std::clamp((p - a).dot(e) / std::max(e.squaredNorm(), 1e-300), 0.0, 1.0) * e;
    const double width = (foot - p).norm();
    const Vec2 middle = 0.5 * (p + foot);
    if (contains(polygon, middle)) {
      if (width < out.strip) out.strip = width, out.strip_at = middle;
    } else if (width < out.notch) {
      out.notch = width, out.notch_at = middle;
    }
  };
  for (size_t i = 0; i < n; ++i)
    for (size_t k = i + 2; k < n; ++k) {
      if (i == 0 && k == n - 1) continue;  // neighbours across the closing vertex
      const Vec2 &a = polygon[i], &b = polygon[(i + 1) % n], &c = polygon[k], &d = polygon[(k + 1) % n];
      if ((b - a).normalized().dot((d - c).normalized()) > -0.9) continue;  // not facing each other
      across(a, c, d), across(b, c, d), across(c, a, b), across(d, a, b);
    }
  // A convex polygon's width (two sides nearly parallel or a vertex over a side).
  for (size_t i = 0; i < n; ++i) {
    const Line2 side{polygon[i], (polygon[(i + 1) % n] - polygon[i]).normalized()};
    double reach = 0.0;
    Vec2 far = polygon[i];
    bool convex_side = true;
    for (const Vec2& v : polygon) {
      const double d = side.signed_distance(v);
      convex_side = convex_side && d > -1e-6;
      if (d > reach) reach = d, far = v;
    }
    if (convex_side && reach < out.strip) out.strip = reach, out.strip_at = far - 0.5 * reach * side.normal();
  }
  return out;
}

// Where the loop comes back onto itself: a vertex on an edge that is not its
// own and not just round a corner from it (a refined outline's round corners
// leave edges of a few hundredths of a millimetre: their ends are near each
// other along the outline, not a touch). Points on `fold_lines` do not count:
// there the two faces meet, as they do along the fold, once folded.
bool touches_itself(const Polygon2& loop, const std::vector<Line2>& fold_lines, Vec2& at) {
  constexpr double kAlongMm = 1.0;  // nearer than this along the outline: the same place
  const size_t n = loop.size();
  std::vector<double> along(n + 1, 0.0);  // outline length from vertex 0
  for (size_t i = 0; i < n; ++i) along[i + 1] = along[i] + (loop[(i + 1) % n] - loop[i]).norm();
  auto apart = [&](size_t i, size_t k) {
    const double d = std::abs(along[i] - along[k]);
    return std::min(d, along[n] - d);
  };
  at = loop.empty() ? Vec2::Zero() : loop.front();
  for (size_t i = 0; i < n; ++i) {
    bool on_fold = false;
    for (const Line2& line : fold_lines) on_fold = on_fold || std::abs(line.signed_distance(loop[i])) < kTouchMm;
    if (on_fold) continue;
    for (size_t k = 0; k < n; ++k) {
      if (k == i || (k + 1) % n == i) continue;  // the vertex's own edges
      if (distance_to_segment(loop[i], loop[k], loop[(k + 1) % n]) >= kTouchMm) continue;
      if (apart(i, k) < kAlongMm || apart(i, (k + 1) % n) < kAlongMm) continue;
      at = loop[i];
      return true;
    }
  }
  return false;
}

bool self_overlaps(const Piece& piece) {
  const std::vector<Polygon2> parts = paper_of(piece);
  for (size_t i = 0; i < parts.size(); ++i)
    for (size_t k = i + 1; k < parts.size(); ++k)
      if (overlap_area(parts[i], parts[k]) > kOverlapMm2) return true;
  return false;
}

// The outline to cut: every edge of the paper less the lines where its
// parts meet (folds and flap edges).
void cut_outline(Piece& piece) {
  std::vector<Segment> inner;
  for (const FoldLine& f : piece.folds) inner.push_back(f.line);
  for (const Segment& s : piece.flap_edges) inner.push_back(s);
  std::vector<Segment> pieces;
  for (const Polygon2& part : paper_of(piece)) {
    for (size_t i = 0; i < part.size(); ++i) {
      const Segment e{part[i], part[(i + 1) % part.size()]};
      const double len = e.length();
      std::vector<std::pair<double, double>> covered;
      for (const Segment& s : inner) {
        double t0 = 0, t1 = 0;
        if (collinear_overlap(e, s.a, s.b, t0, t1)) covered.push_back({t0, t1});
      }
      std::sort(covered.begin(), covered.end());
      double at = 0.0;
      const Vec2 u = (e.b - e.a) / len;
      for (const auto& [t0, t1] : covered) {
        if (t0 > at + kTolerance) pieces.push_back({e.a + at * u, e.a + t0 * u});
        at = std::max(at, t1);
      }
      if (at < len - kTolerance) pieces.push_back({e.a + at * u, e.b});
    }
  }
  // Chain the segments into closed loops.
  std::vector<bool> used(pieces.size(), false);
  for (size_t start = 0; start < pieces.size(); ++start) {
    if (used[start]) continue;
    used[start] = true;
    Polygon2 loop{pieces[start].a, pieces[start].b};
    for (bool extended = true; extended;) {
      extended = false;
      for (size_t k = 0; k < pieces.size(); ++k) {
        if (used[k]) continue;
        const Vec2& end = loop.back();
        if ((pieces[k].a - end).norm() < 1e-6) {
          loop.push_back(pieces[k].b);
        } else if ((pieces[k].b - end).norm() < 1e-6) {
          loop.push_back(pieces[k].a);
        } else {
          continue;
        }
        used[k] = true;
        extended = true;
      }
    }
    if ((loop.front() - loop.back()).norm() < 1e-6) loop.pop_back();
    piece.cut.push_back(loop);
  }
}

// A piece printed apart as two: its front with what hangs on it, and its reverse.
std::vector<Piece> split(const Piece& piece) {
  auto on_edge = [](const Polygon2& outline, const Segment& s) {
    for (size_t k = 0; k < outline.size(); ++k) {
      double t0 = 0, t1 = 0;
      if (collinear_overlap(s, outline[k], outline[(k + 1) % outline.size()], t0, t1)) return true;
    }
    return false;
  };
  std::vector<Piece> halves(2);
  for (int h = 0; h < 2; ++h) {
    Piece& half = halves[h];
    const Polygon2& outline = piece.faces[h].outline;
    half.part = piece.part;
    half.patch = piece.patch;
    half.name = piece.name + (h ? " back" : " front");
    half.faces = {piece.faces[h]};
    for (const GlueTab& t : piece.tabs)
      if (on_edge(outline, t.base)) half.tabs.push_back(t);
    for (const FoldLine& f : piece.folds)
      if (on_edge(outline, f.line)) half.folds.push_back(f);
    for (const Segment& e : piece.flap_edges)
      if (on_edge(outline, e)) half.flap_edges.push_back(e);
    for (const GlueMark& g : piece.marks)
      if (overlap_area(g.outline, outline) > kOverlapMm2) half.marks.push_back(g);
    for (const SlitCut& c : piece.slits)
      if (contains(outline, 0.5 * (c.line.a + c.line.b))) half.slits.push_back(c);
    for (const Vec2& v : piece.registration)
      if (contains(outline, v)) half.registration.push_back(v);
  }
  return halves;
}

}  // namespace

PieceMaker::PieceMaker(const BlueprintJoints& made)
    : plan(made), m(made.m), options(made.options), joints(made.joints), part_of(made.part_of) {}

std::vector<Segment> PieceMaker::busy_segments(int patch) const {
  std::vector<Segment> busy;
  for (const Hinge& h : m.hinges)
    if (h.patches[0] == patch || h.patches[1] == patch) busy.push_back({h.line[0], h.line[1]});
  for (const Joint& j : joints)
    if (j.carrier == patch && j.kind != Joint::GlueArea) busy.push_back(j.base);
  return busy;
}

Piece PieceMaker::build_piece(int patch, int fold_edge) const {
  const Patch& p = m.patches[patch];
  Piece piece;
  piece.patch = patch;
  piece.part = part_of[patch];
  piece.name = plan.patch_name(patch);
  const Affine2 front = flat_to_sheet();
  piece.faces.push_back({1, mapped(front, p.polygon), front, "", Vec2::Zero(), Vec2::Zero()});
  Affine2 back;
  const bool duplex = fold_edge == kDuplex;
  const bool two_sided = fold_edge != kSingle && !duplex;
  if (duplex) piece.back_side.push_back({-1, piece.faces.front().outline, front, "", Vec2::Zero(), Vec2::Zero()});
  if (fold_edge >= 0) {
    const Vec2 a = p.polygon[fold_edge], b = p.polygon[(fold_edge + 1) % p.polygon.size()];
    back = front * reflection(a, b);
    piece.folds.push_back({{front(a), front(b)}, FoldKind::Mountain});
  } else if (fold_edge == kApart) {
    // No fold fits: the reverse, with its tabs, mirrored across an upright
    // line clear of the front and its tabs, to be glued on by eye.
    double patch_reach = -1e300;
    for (const Vec2& v : p.polygon) patch_reach = std::max(patch_reach, v.x());
    double front_reach = patch_reach, back_reach = patch_reach;  // rightmost x, with each half's tabs
    for (const Joint& j : joints) {
      if (j.carrier != patch || j.kind == Joint::GlueArea) continue;
      double& reach = j.tab_half > 0 ? front_reach : back_reach;
      for (const Vec2& v : j.tab) reach = std::max(reach, v.x());
    }
    const double x = 0.5 * (front_reach + back_reach + options.gap_mm);
    back = front * reflection(Vec2(x, 0), Vec2(x, 1));
  }
  if (two_sided) {
    Polygon2 outline = mapped(back, p.polygon);
    std::reverse(outline.begin(), outline.end());
    piece.faces.push_back({-1, outline, back, "", Vec2::Zero(), Vec2::Zero()});
  }
  if (fold_edge == kApart)
    for (const Vec2& v : registration_points(p.polygon)) {
      piece.registration.push_back(front(v));
      piece.registration.push_back(back(v));
    }
  auto half = [&](int face) { return face > 0 || !two_sided ? front : back; };
  for (const Joint& j : joints) {
    if (j.carrier == patch && j.kind != Joint::GlueArea) {
      GlueTab tab;
      tab.label = j.label;
      tab.outline = mapped(half(j.tab_half), j.tab);
      tab.base = {tab.outline[0], tab.outline[1]};  // a trapezoid's first edge stands on the piece
      tab.hinge = j.hinge;
      tab.destination_part = part_of[j.destination];
      tab.destination_patch = j.destination;
      tab.destination_face = j.mark_face;
      tab.covers_face = j.kind != Joint::SlitTab;
      tab.from_destination = half(j.tab_half) * j.mark_to_tab;
      tab.side = duplex ? j.tab_half : 1;
      piece.tabs.push_back(tab);
      if (j.kind == Joint::HingeTab)
        piece.folds.push_back({tab.base, FoldKind::Valley});
      else
        piece.flap_edges.push_back(tab.base);
    }
    if (j.carrier == patch && j.kind == Joint::GlueArea)
      piece.marks.push_back(mark(j.label, j.mark, j.carrier_face, part_of[j.destination], half, two_sided, true, duplex));
    if (j.destination == patch) {
      piece.marks.push_back(mark(j.label, j.mark, j.mark_face, part_of[j.carrier], half, two_sided, false, duplex));
      if (j.kind == Joint::SlitTab) add_slit(piece, j.slit, -1, j.slit_needed, half, two_sided, j.label);
    }
  }
  for (const Slit& s : m.slits) {
    if (s.patch != patch) continue;
    double width = 0.0;  // the slide patch's
    const Segment extent = plan.slide_slit(s, width);
    add_slit(piece, extent, s.slide_patch, width, half, two_sided);
  }
  return piece;
}

std::vector<std::string> PieceMaker::craft_problems(const Piece& piece) const {
  const CraftLimits& craft = options.craft;
  std::vector<std::string> out;
  // Short of a limit by less than a tenth of a millimetre is at it: no
  // knife or ruler holds finer (and round corners are drawn that coarsely).
  constexpr double kReadMm = 0.1;
  const Narrowest narrowest = narrowest_places(m.patches[piece.patch].polygon);
  const std::string name = "piece " + std::to_string(piece.part) + " (" + piece.name + ")";
  auto on_sheet = [&](const Vec2& flat) {
    const Vec2 at = piece.faces.front().from_flat(flat);
    return " near (" + fmt(at.x()) + ", " + fmt(at.y()) + ") mm on its sheet";
  };
  if (narrowest.strip < craft.min_strip_mm - kReadMm)
    out.push_back(name + " is " + fmt(narrowest.strip) + " mm wide" + on_sheet(narrowest.strip_at) + ", under the " +
                  fmt(craft.min_strip_mm, 0) + " mm a knife cuts cleanly");
  if (narrowest.notch < craft.min_notch_mm - kReadMm)
    out.push_back(name + " has a notch " + fmt(narrowest.notch) + " mm wide" + on_sheet(narrowest.notch_at) +
                  ", under the " + fmt(craft.min_notch_mm, 0) + " mm a knife turns in");
  std::vector<Line2> folds;
  for (const FoldLine& f : piece.folds)
    if (f.kind == FoldKind::Mountain) folds.push_back({f.line.a, (f.line.b - f.line.a).normalized()});
  for (size_t i = 0; i < piece.cut.size(); ++i) {
    const Polygon2& loop = piece.cut[i];
    const double area = std::abs(signed_area(loop));
    Vec2 at = Vec2::Zero();
    if (touches_itself(loop, folds, at) || area < 0.5)  // a sliver loop: two cuts along one line
      out.push_back("the cut outline of " + name + " touches itself near (" + fmt(at.x()) + ", " + fmt(at.y()) +
                    ") mm on its sheet");
    for (size_t k = 0; k < piece.cut.size() && area >= 0.5; ++k) {
      if (k != i && contains(piece.cut[k], loop.front()) && area < craft.min_hole_mm2)
        out.push_back("piece " + std::to_string(piece.part) + " has a hole of " + fmt(area) + " mm^2, under the " +
                      fmt(craft.min_hole_mm2, 0) + " mm^2 a knife can cut");
    }
  }
  return out;
}

void PieceMaker::orient(Piece& piece, double width, double height) const {
  const Polygon2 hull = convex_hull(points_of(piece));  // its box is the piece's
  double best_area = 1e300, best_angle = 0.0;
  bool fits = false;
  auto consider = [&](double a) {
    const Affine2 r = rotation(a);
    std::vector<Vec2> turned;
    for (const Vec2& v : hull) turned.push_back(r(v));
    const Vec2 size = box_of(turned).sizes();
    const double w = std::max(size.x(), caption_width(piece)), h = size.y() + kCaptionMm + 1.5;
    const bool ok = w <= width - 1e-6 && h <= height - 1e-6;  // with room for rounding
    const double area = w * h * (size.x() >= size.y() ? 1.0 : 1.02);  // landscape breaks ties
    if ((ok && !fits) || (ok == fits && area < best_area - 1e-9)) {
      fits = ok;
      best_area = area;
      best_angle = a;
    }
  };
  // The smallest box has a side along a side of the convex hull.
  for (size_t i = 0; i < hull.size(); ++i) {
    const Vec2 d = hull[(i + 1) % hull.size()] - hull[i];
    if (d.norm() < 1.0) continue;
    const double a = -std::atan2(d.y(), d.x());
    consider(a);
    consider(a + 0.5 * kPi);
  }
  consider(0.0);
  consider(0.5 * kPi);
  transform(piece, rotation(best_angle));
  settle(piece);
  if (!fits) {
    const Vec2 size = piece.bounds.sizes();
    throw Error("blueprint: piece " + std::to_string(piece.part) + " (" + piece.name +
                (piece.faces.size() > 1 ? ", front and reverse side by side" : "") + ") needs " +
                fmt(std::min(size.x(), size.y())) + " x " + fmt(std::max(size.x(), size.y())) + " mm, more than the " +
                fmt(width) + " x " + fmt(height) + " mm printable on " + to_string(options.paper) +
                " paper inside the margins: choose larger paper (or smaller margins), or scale the design down");
  }
}

std::vector<Piece> PieceMaker::make_pieces(int patch, double width, double height) const {
  const Patch& p = m.patches[patch];
  if (p.role == PatchRole::Ground) {
    Piece piece = build_piece(patch, kSingle);
    cut_outline(piece);
    orient(piece, width, height);
    return {piece};
  }
  if (options.duplex) {
    Piece piece = build_piece(patch, kDuplex);
    if (self_overlaps(piece))
      throw Error("blueprint: the glue tabs of " + plan.piece_name(patch) + " overlap each other or its face");
    cut_outline(piece);
    orient(piece, width, height);
    return {piece};
  }
  // The fold edge: a free edge with the whole patch on one side of it, so
  // the mirrored reverse lies clear; the most compact valid piece wins, of
  // those whose line holds no other vertex of the patch if there are any
  // (mirrored, that vertex would meet itself: the outline would touch itself).
  const std::vector<Segment> busy = busy_segments(patch);
  const size_t n = p.polygon.size();
  Piece best;
  double best_area = 1e300;
  bool best_clean = false;
  for (size_t i = 0; i < n; ++i) {
    const Segment e{p.polygon[i], p.polygon[(i + 1) % n]};
    if (e.length() < 2.0 || side_of(p.polygon, e.a, e.b) == 0) continue;
    bool free = true;
    for (const Segment& s : busy) {
      double t0 = 0, t1 = 0;
      free = free && !collinear_overlap(e, s.a, s.b, t0, t1);
    }
    if (!free) continue;
    const Line2 line{e.a, (e.b - e.a).normalized()};
    bool clean = true;
    for (size_t k = 0; k < n; ++k)
      clean = clean && (k == i || k == (i + 1) % n || std::abs(line.signed_distance(p.polygon[k])) > kTouchMm);
    if (best_clean && !clean) continue;
    Piece piece = build_piece(patch, static_cast<int>(i));
    if (self_overlaps(piece)) continue;
    cut_outline(piece);
    try {
      orient(piece, width, height);
    } catch (const Error&) {
      continue;
    }
    const double area = piece.bounds.volume() - 1e-3 * e.length();
    if ((clean && !best_clean) || area < best_area) {
      best_area = area;
      best = piece;
      best_clean = clean;
    }
  }
  if (!best.faces.empty()) return {best};
  Piece piece = build_piece(patch, kApart);
  if (self_overlaps(piece))
    throw Error("blueprint: the glue tabs of " + plan.piece_name(patch) + " overlap each other or its faces");
  cut_outline(piece);
  try {
    orient(piece, width, height);
    return {piece};
  } catch (const Error&) {
  }
  std::vector<Piece> halves = split(piece);
  for (Piece& half : halves) {
    cut_outline(half);
    orient(half, width, height);  // throws with the sizes when even one face does not fit
  }
  return halves;
}

void attach_textures(Piece& piece, const std::vector<TextureFile>& textures, const std::string& directory) {
  for (const TextureFile& t : textures) {
    if (t.patch < 0) continue;  // the page
    const int patch = t.patch;
    const int face = t.face;
    std::filesystem::path path = t.path;
    if (path.is_relative() && !directory.empty()) path = std::filesystem::path(directory) / path;
    const Vec2 origin = t.origin_mm;
    const Vec2 size = t.size_mm;
    for (std::vector<PieceFace>* faces : {&piece.faces, &piece.back_side})
      for (PieceFace& f : *faces)
        if (patch == piece.patch && f.face == face) f.texture = path.string(), f.texture_origin = origin, f.texture_size = size;
    for (GlueTab& tab : piece.tabs)
      if (tab.covers_face && patch == tab.destination_patch && face == tab.destination_face)
        tab.texture = path.string(), tab.texture_origin = origin, tab.texture_size = size;
  }
}

}  // namespace popup::blueprint_detail
