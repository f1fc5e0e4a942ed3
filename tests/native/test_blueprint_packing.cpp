// Packing the blueprint's pieces: as few sheets as the shapes allow (pieces
// nest into the gaps of others), never two pieces closer than the gap, and
// the same sheets every time. The gap is checked here on the polygons
// themselves, not on the packer's grid.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "fabrication/blueprint_geometry.h"
#include "fabrication/blueprint_packing.h"
#include "popup/blueprint.h"
#include "popup/design_file.h"
#include "support.h"

namespace popup {
namespace {

using blueprint_detail::pack;
using blueprint_detail::settle;

const Eigen::AlignedBox2d kA4Area(Vec2(10, 10), Vec2(200, 275));  // A4 inside the default margins and footer
constexpr double kGap = 4.0;

Piece piece_of(int part, const Polygon2& outline) {
  Piece piece;
  piece.part = part;
  piece.name = "P";
  piece.faces.push_back({1, outline, {}, "", Vec2::Zero(), Vec2::Zero()});
  settle(piece);
  return piece;
}

Polygon2 rectangle(double w, double h) { return {Vec2(0, 0), Vec2(w, 0), Vec2(w, h), Vec2(0, h)}; }

double segment_distance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 d = b - a;
  const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * d)).norm();
}

bool inside(const Vec2& p, const Polygon2& polygon) {
  bool in = false;
  for (size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Vec2 &a = polygon[i], &b = polygon[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y()))
      in = !in;
  }
  return in;
}

// The distance between two polygons' paper: 0 when one's vertex lies inside
// the other, else the least distance between their edges (two segments are
// nearest at an end of one of them, when they do not cross).
double distance(const Polygon2& a, const Polygon2& b) {
  if (inside(a.front(), b) || inside(b.front(), a)) return 0.0;
  double least = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < a.size(); ++i)
    for (size_t j = 0; j < b.size(); ++j) {
      const Vec2 &p = a[i], &q = a[(i + 1) % a.size()], &r = b[j], &s = b[(j + 1) % b.size()];
      const auto cross = [](const Vec2& u, const Vec2& v) { return u.x() * v.y() - u.y() * v.x(); };
      const double d1 = cross(q - p, r - p), d2 = cross(q - p, s - p), d3 = cross(s - r, p - r), d4 = cross(s - r, q - r);
      if (((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0))) return 0.0;
      least = std::min({least, segment_distance(p, r, s), segment_distance(q, r, s), segment_distance(r, p, q),
                        segment_distance(s, p, q)});
    }
  return least;
}

std::vector<Polygon2> paper(const Piece& piece) {
  std::vector<Polygon2> parts;
  for (const PieceFace& face : piece.faces) parts.push_back(face.outline);
  for (const GlueTab& tab : piece.tabs) parts.push_back(tab.outline);
  return parts;
}

// Every piece once, its paper inside `area`, and on each sheet no two
// pieces' paper nearer than `gap`.
void expect_apart(const std::vector<BlueprintPage>& pages, size_t pieces, const Eigen::AlignedBox2d& area,
                  double gap, const std::string& what) {
  size_t placed = 0;
  for (size_t sheet = 0; sheet < pages.size(); ++sheet) {
    const std::vector<Piece>& on = pages[sheet].pieces;
    placed += on.size();
    for (size_t i = 0; i < on.size(); ++i) {
      for (const Polygon2& part : paper(on[i]))
        for (const Vec2& v : part)
          EXPECT_TRUE(area.exteriorDistance(v) < 1e-9) << what << ": piece " << on[i].part << " leaves the area";
      for (size_t j = i + 1; j < on.size(); ++j) {
        double least = std::numeric_limits<double>::infinity();
        for (const Polygon2& a : paper(on[i]))
          for (const Polygon2& b : paper(on[j])) least = std::min(least, distance(a, b));
        EXPECT_GE(least, gap - 1e-9) << what << ": pieces " << on[i].part << " and " << on[j].part << " on sheet "
                                     << sheet + 1;
      }
    }
  }
  EXPECT_EQ(placed, pieces) << what;
}

TEST(Pack, PiecesWhosePaperFitsNSheetsPackOnN) {
  // Eight quarter sheets: two sheets.
  std::vector<Piece> quarters;
  for (int i = 0; i < 8; ++i) quarters.push_back(piece_of(i + 1, rectangle(85, 115)));
  const std::vector<BlueprintPage> two = pack(quarters, kA4Area, kGap);
  EXPECT_EQ(two.size(), 2u);
  expect_apart(two, quarters.size(), kA4Area, kGap, "quarters");

  // Three strips longer than the sheet is wide: turned, side by side on one.
  std::vector<Piece> strips;
  for (int i = 0; i < 3; ++i) strips.push_back(piece_of(i + 1, rectangle(250, 30)));
  const std::vector<BlueprintPage> one = pack(strips, kA4Area, kGap);
  EXPECT_EQ(one.size(), 1u);
  expect_apart(one, strips.size(), kA4Area, kGap, "strips");
}

TEST(Pack, APieceNestsInTheGapOfAConcaveOne) {
  // An L whose box fills the sheet, and a card that fits in its corner: one
  // sheet by shape, where boxes would take two.
  const Polygon2 ell{Vec2(0, 0), Vec2(180, 0), Vec2(180, 40), Vec2(40, 40), Vec2(40, 250), Vec2(0, 250)};
  const std::vector<Piece> pieces{piece_of(1, ell), piece_of(2, rectangle(120, 180))};
  const std::vector<BlueprintPage> pages = pack(pieces, kA4Area, kGap);
  EXPECT_EQ(pages.size(), 1u);
  expect_apart(pages, pieces.size(), kA4Area, kGap, "L and card");
}

TEST(Pack, TheSameDesignPacksTheSameAndNoPiecesNearerThanTheGap) {
  // The bench pairs as solve makes them: every piece at least the gap from
  // every other on its sheet, and the same sheets a second time.
  for (const char* name : {"solved_car_robot", "solved_egg_chick", "solved_caterpillar_butterfly"}) {
    const Design design = read_design(testing::fixture_path(name));
    const Blueprint a = layout_blueprint(design), b = layout_blueprint(design);
    std::vector<BlueprintPage> pages = a.pages;
    expect_apart(pages, static_cast<size_t>(a.piece_count()), a.printable(), BlueprintOptions().gap_mm, name);
    ASSERT_EQ(a.pages.size(), b.pages.size()) << name;
    for (size_t sheet = 0; sheet < a.pages.size(); ++sheet) {
      ASSERT_EQ(a.pages[sheet].pieces.size(), b.pages[sheet].pieces.size()) << name;
      for (size_t i = 0; i < a.pages[sheet].pieces.size(); ++i)
        EXPECT_EQ(a.pages[sheet].pieces[i].bounds.min(), b.pages[sheet].pieces[i].bounds.min()) << name;
    }
  }
}

}  // namespace
}  // namespace popup
