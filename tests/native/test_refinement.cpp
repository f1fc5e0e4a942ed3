// Patch refinement (paper 4.3): what is cut, what is always kept, and that
// the refined design still works.
#include "popup/refinement.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "popup/blueprint.h"
#include "popup/collision.h"
#include "popup/design_check.h"
#include "popup/motion.h"
#include "support.h"

namespace popup::testing {
namespace {

// pm_root spans |x| <= 50; its hinges run along x, so x does not change
// over the motion. Pictures of |x| <= 30 leave a 20 mm band redundant on
// each side of every patch, in both states.
struct Narrow {
  Design design = example("pm_root");
  Pattern source, target;
  explicit Narrow(double half_width = 30.0) {
    simulate(design);
    const std::string tag = std::to_string(static_cast<int>(half_width));
    source = load_pattern(write_picture("refine_source_" + tag,
                                        [=](double x, double y) { return std::abs(x) <= half_width && y >= -40 && y <= 40; }));
    target = load_pattern(write_picture("refine_target_" + tag,
                                        [=](double x, double y) { return std::abs(x) <= half_width && y >= -70 && y <= 10; }));
    PageOptions page;
    page.margin_mm = 5.0;
    place_on_page(source, target, page);
  }
};

double area(const Polygon2& p) { return std::abs(signed_area(p)); }

// Even-odd crossing test, written here so that the checks below share no
// code with what they check.
bool in_polygon(const Polygon2& polygon, double x, double y) {
  bool inside = false;
  for (size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Vec2& a = polygon[i];
    const Vec2& b = polygon[j];
    if ((a.y() > y) != (b.y() > y) && x < a.x() + (y - a.y()) * (b.x() - a.x()) / (b.y() - a.y())) inside = !inside;
  }
  return inside;
}

// What a reader sees in each flat state, on a 0.5 mm grid: the cells that
// some posed picture patch covers, and of those the cells inside `picture`.
constexpr double kCellMm = 0.5, kGridFrom = -104.75;
constexpr int kGridCells = 420;
struct SeenCells {
  long paper[2] = {0, 0};
  long in_picture[2] = {0, 0};
  std::vector<bool> seen_in_picture[2];  // row by row from kGridFrom
};

SeenCells seen_cells(const Mechanism& m, const std::function<bool(int, double, double)>& picture) {
  SeenCells seen;
  for (int state = 0; state < 2; ++state) {
    const std::vector<Pose> poses = patch_poses(m, static_cast<double>(state));
    std::vector<Polygon2> posed;
    for (const Patch& p : m.patches) {
      if (p.role == PatchRole::Tab) continue;
      Polygon2 q;
      for (const Vec2& v : p.polygon) q.push_back((poses[static_cast<size_t>(p.id)] * Vec3(v.x(), v.y(), 0.0)).head<2>());
      posed.push_back(q);
    }
    for (int row = 0; row < kGridCells; ++row)
      for (int column = 0; column < kGridCells; ++column) {
        const double x = kGridFrom + kCellMm * column, y = kGridFrom + kCellMm * row;
        const bool covered = std::any_of(posed.begin(), posed.end(), [&](const Polygon2& q) { return in_polygon(q, x, y); });
        seen.paper[state] += covered;
        seen.in_picture[state] += covered && picture(state, x, y);
        seen.seen_in_picture[state].push_back(covered && picture(state, x, y));
      }
  }
  return seen;
}

TEST(Refinement, CutsThePaperOutsideBothPicturesTheGroundIncluded) {
  Narrow n;
  const Design whole = n.design;
  const RefinementReport report = refine(n.design, n.source, n.target);
  EXPECT_TRUE(report.kept_whole.empty());
  // Every picture patch of the root is cut, the ground too (it is printed
  // and glued onto the page); the pull-tab is not.
  EXPECT_EQ(report.cropped_patches, (std::vector<int>{0, 1, 2, 3}));
  for (const Patch& p : n.design.mechanism.patches) {
    if (p.role != PatchRole::Tab) continue;
    EXPECT_NEAR(area(p.polygon), area(whole.mechanism.patches[static_cast<size_t>(p.id)].polygon), 1e-9);
  }
  for (int s = 0; s < 2; ++s) {
    // Of the 2 x 20 mm bands on each patch only the hinge strips stay.
    EXPECT_LT(report.after.redundant[s], report.before.redundant[s] - 1500.0) << "state " << s;
    // Never at the cost of the picture: nothing that showed it is gone.
    EXPECT_LE(report.after.unrepresented[s], report.before.unrepresented[s] + 1e-6) << "state " << s;
  }
  EXPECT_GT(report.removed_mm2, 2000.0);
  EXPECT_NEAR(report.before.paper + report.added_mm2 - report.after.paper, report.removed_mm2, 1e-6);
}

TEST(Refinement, KeepsAStripAlongEveryHingeAndTheDesignStillWorks) {
  Narrow n;
  const Mechanism whole = n.design.mechanism;
  const RefineOptions options;
  refine(n.design, n.source, n.target, options);
  const Mechanism& m = n.design.mechanism;
  for (const Hinge& h : m.hinges) {
    const Hinge& tree = whole.hinges[static_cast<size_t>(h.id)];
    const bool pull_tab = h.node < 0;
    // The hinges of the picture patches run across the pictures' |x| <= 30
    // and a little past it, no further: the rest of the strip was redundant.
    // The pull-tab's is kept whole.
    const double length = (h.line[1] - h.line[0]).norm();
    if (pull_tab) {
      EXPECT_NEAR(length, (tree.line[1] - tree.line[0]).norm(), 1e-9) << "hinge " << h.id;
    } else {
      EXPECT_GT(length, 58.0) << "hinge " << h.id;
      EXPECT_LT(length, 66.0) << "hinge " << h.id;
    }
    for (const Vec2& end : h.line) EXPECT_LT(distance_to_segment(end, tree.line[0], tree.line[1]), 1e-9) << "hinge " << h.id;
    for (int side = 0; side < 2; ++side) {
      const Patch& p = m.patches[static_cast<size_t>(h.patches[side])];
      // Points along the whole hinge, and a knife's width into the patch, are still paper.
      const Vec2 normal = Vec2(-(h.line[1] - h.line[0]).y(), (h.line[1] - h.line[0]).x()).normalized();
      for (double s = 0.02; s <= 0.98; s += 0.12) {
        const Vec2 q = h.line[0] + s * (h.line[1] - h.line[0]);
        EXPECT_TRUE(inside_or_on(p.polygon, q, 1e-6)) << "hinge " << h.id << " patch " << p.id;
        const double width = 0.95 * options.craft.min_strip_mm;
        EXPECT_TRUE(in_polygon(p.polygon, (q + width * normal).x(), (q + width * normal).y()) ||
                    in_polygon(p.polygon, (q - width * normal).x(), (q - width * normal).y()))
            << "hinge " << h.id << " patch " << p.id << " at " << s;
      }
      // Beyond it, 2 mm from the tree's hinge at x = +-45, no paper is left.
      if (pull_tab || p.role == PatchRole::Tab) continue;
      for (double x : {-45.0, 45.0}) {
        const double along = (x - tree.line[0].x()) / (tree.line[1].x() - tree.line[0].x());
        const Vec2 q = tree.line[0] + along * (tree.line[1] - tree.line[0]);
        EXPECT_FALSE(in_polygon(p.polygon, (q + 2.0 * normal).x(), (q + 2.0 * normal).y()) ||
                     in_polygon(p.polygon, (q - 2.0 * normal).x(), (q - 2.0 * normal).y()))
            << "hinge " << h.id << " patch " << p.id << " at x = " << x;
      }
    }
  }
  // Away from the hinges, the redundant band is gone: (45, 15) on the coupler.
  EXPECT_FALSE(contains(m.patches[2].polygon, Vec2(45.0, 15.0)));
  EXPECT_TRUE(contains(m.patches[2].polygon, Vec2(0.0, 15.0)));
  EXPECT_TRUE(find_collisions(m).collision_free);

  // Written and read back, the outlines are the file's.
  const std::string path = temp_path("refined.json");
  write_design(n.design, path);
  const Design back = read_design(path);
  EXPECT_EQ(back.outlines.size(), 4u);
  EXPECT_NEAR(area(back.mechanism.patches[2].polygon), area(m.patches[2].polygon), 1e-9);
  ASSERT_TRUE(back.refinement.has_value());
  EXPECT_EQ(back.refinement->cropped_patches.size(), 4u);
}

TEST(Refinement, AHingeWherePatchesNeedLittlePaperKeepsAWorkingHinge) {
  // Pictures 4 mm wide need 4 mm of each hinge; a working hinge needs 8.
  Narrow n(2.0);
  const RefineOptions options;
  const RefinementReport report = refine(n.design, n.source, n.target, options);
  EXPECT_EQ(report.cropped_patches, (std::vector<int>{0, 1, 2, 3}));
  for (const Hinge& h : n.design.mechanism.hinges) {
    if (h.node < 0) continue;
    const double length = (h.line[1] - h.line[0]).norm();
    EXPECT_GE(length, options.craft.min_hinge_mm - 1e-6) << "hinge " << h.id;
    // About the pictures' middle, where the paper is.
    EXPECT_LT(std::abs(0.5 * (h.line[0].x() + h.line[1].x())), 1.0) << "hinge " << h.id;
    // The hinge from the ground (patch 0) runs along the pull-tab's, at
    // y = 10 for |x| <= 10, where the ground keeps paper for the pull-tab:
    // it keeps that stretch too, or a notch would be left between them.
    const bool beside_the_pull_tab = h.patches[0] == 0 || h.patches[1] == 0;
    if (beside_the_pull_tab && std::abs(h.line[0].y() - 10.0) < 1e-9)
      EXPECT_GE(length, 20.0) << "hinge " << h.id;
    else
      EXPECT_LT(length, options.craft.min_hinge_mm + 1.0) << "hinge " << h.id;
  }
  EXPECT_TRUE(check_design(n.design).ok());
}

TEST(Refinement, PaperInsideBothPicturesStaysEvenHiddenAndPatchesGrowIntoIt) {
  // Pictures 120 mm wide in both states, the pop-up 100 mm: no paper is
  // redundant, so none is cut, not even the paper lying under other paper
  // (it is what shows a picture wherever paper above it is cut), and the
  // patches grow sideways into the pictures, where nothing folds through
  // them.
  Narrow n(60.0);
  auto pictures = [&](int s, double x, double y) {
    return std::abs(x) <= 60 && (s == 0 ? y >= -40 && y <= 40 : y >= -70 && y <= 10);
  };
  const SeenCells before = seen_cells(n.design.mechanism, pictures);
  const RefinementReport report = refine(n.design, n.source, n.target);
  EXPECT_LT(report.removed_mm2, 1.0);
  EXPECT_FALSE(report.grown_patches.empty());
  EXPECT_GT(report.added_mm2, 500.0);
  EXPECT_TRUE(check_design(n.design).ok());
  const SeenCells after = seen_cells(n.design.mechanism, pictures);
  for (int s = 0; s < 2; ++s) {
    // What grew is seen inside the pictures, and nothing seen was lost.
    EXPECT_GT(after.in_picture[s], before.in_picture[s] + 1000) << "state " << s;
    EXPECT_EQ(after.paper[s] - before.paper[s], after.in_picture[s] - before.in_picture[s]) << "state " << s;
    for (size_t k = 0; k < before.seen_in_picture[s].size(); ++k) {
      if (before.seen_in_picture[s][k]) {
        ASSERT_TRUE(after.seen_in_picture[s][k]) << "state " << s << " cell " << k;
      }
    }
  }
}

// Cells seen inside the picture before and not after, that lie in a part of
// that loss wider than `width`: some disc of that width is all lost.
int lost_in_wide_parts(const SeenCells& before, const SeenCells& after, int state, double width) {
  const std::vector<bool>&was = before.seen_in_picture[state], &is = after.seen_in_picture[state];
  auto lost = [&](int row, int column) {
    if (row < 0 || column < 0 || row >= kGridCells || column >= kGridCells) return false;
    const size_t i = static_cast<size_t>(row * kGridCells + column);
    return was[i] && !is[i];
  };
  const int r = static_cast<int>(std::ceil(0.5 * width / kCellMm));
  int wide = 0;
  for (int row = 0; row < kGridCells; ++row)
    for (int column = 0; column < kGridCells; ++column) {
      if (!lost(row, column)) continue;
      bool all_lost = true;  // the disc of radius width/2 round the cell
      for (int dy = -r; dy <= r && all_lost; ++dy)
        for (int dx = -r; dx <= r && all_lost; ++dx)
          if (dx * dx + dy * dy <= r * r) all_lost = lost(row + dy, column + dx);
      wide += all_lost;
    }
  return wide;
}

TEST(Refinement, PaperSeenInsideAPictureIsCutOnlyInSliversNarrowerThanAKnife) {
  // Every example design, against two pictures that each cover part of it:
  // the picture each flat state shows keeps every cell of paper it had, but
  // for slivers narrower than a knife cuts (dropped, not printed).
  for (const std::string name : {"figure9", "vm_on_pm_inner", "sm_on_pm", "ep_on_vm", "five_mechanisms"}) {
    Design design = example(name);
    simulate(design);
    auto picture = [](int state, double x, double y) {
      return state == 0 ? std::hypot(x - 10, y) <= 45 : std::abs(x) + std::abs(y + 10) <= 55;
    };
    Pattern source = load_pattern(write_picture(name + "_seen_source", [&](double x, double y) { return picture(0, x, y); }));
    Pattern target = load_pattern(write_picture(name + "_seen_target", [&](double x, double y) { return picture(1, x, y); }));
    PageOptions page;
    page.margin_mm = 5.0;
    place_on_page(source, target, page);
    // Pictures are rasters with simplified outlines: judge only cells well inside them.
    auto clearly_inside = [&](int state, double x, double y) {
      return picture(state, x, y) && picture(state, x + 2, y) && picture(state, x - 2, y) && picture(state, x, y + 2) &&
             picture(state, x, y - 2);
    };
    const SeenCells before = seen_cells(design.mechanism, clearly_inside);
    const RefinementReport report = refine(design, source, target);
    const SeenCells after = seen_cells(design.mechanism, clearly_inside);
    EXPECT_FALSE(report.cropped_patches.empty()) << name;
    for (int s = 0; s < 2; ++s) {
      EXPECT_EQ(lost_in_wide_parts(before, after, s, RefineOptions().craft.min_strip_mm), 0) << name << " state " << s;
      // The slivers are few: figure9's second state loses the most, 0.54%.
      EXPECT_LE(before.in_picture[s] - after.in_picture[s], before.in_picture[s] / 100) << name << " state " << s;
      EXPECT_LE(after.paper[s], before.paper[s]) << name << " state " << s;
    }
  }
}

TEST(Refinement, KeepsTheGlueOfEveryGluedPatch) {
  // ep_on_pm: extended patches glued onto the root; pictures far narrower
  // than the paper still leave every glued patch enough glue on its host,
  // and no more than it needs.
  Design design = example("ep_on_pm");
  simulate(design);
  Pattern source = load_pattern(write_picture("glue_source", [](double x, double y) { return std::abs(x) <= 5 && std::abs(y) <= 5; }));
  Pattern target = load_pattern(write_picture("glue_target", [](double x, double y) { return std::abs(x) <= 5 && std::abs(y) <= 5; }));
  PageOptions page;
  page.margin_mm = 5.0;
  place_on_page(source, target, page);
  const Design whole = design;
  const RefineOptions options;
  const RefinementReport report = refine(design, source, target, options);
  ASSERT_FALSE(report.cropped_patches.empty());
  for (const Patch& p : design.mechanism.patches) {
    if (p.glued_to < 0) continue;
    const Patch& base = design.mechanism.patches[static_cast<size_t>(p.glued_to)];
    const double overlap_before =
        overlap_area(whole.mechanism.patches[static_cast<size_t>(p.id)].polygon,
                     whole.mechanism.patches[static_cast<size_t>(p.glued_to)].polygon);
    // Glue on both pieces: at least the minimum, or all there was.
    const double glue = overlap_area(p.polygon, base.polygon);
    EXPECT_GE(glue + 1e-6, std::min(options.min_glue_mm2, overlap_before)) << "patch " << p.id;
    // And little more: the extended patches lie outside both pictures, so
    // each keeps its glue and nothing else (it had 262-438 mm^2 of overlap).
    if (p.role == PatchRole::Extended) {
      EXPECT_LE(area(p.polygon), 2.0 * options.min_glue_mm2) << "patch " << p.id;
    }
  }
}

TEST(Refinement, APieceOnAThinOverlapKeepsGlueBesideItsHostNotAllOfItself) {
  // ep_on_pm's first extended patch moved out to x in [49, 94]: it overlaps
  // its host (|x| <= 50) in a band 1 mm wide, too thin for a knife to cut
  // glue out of. It keeps all that overlap and a knife's width beside it,
  // and loses the rest, which lies outside both pictures.
  Design design = example("ep_on_pm");
  design.tree.nodes[1].parameters = {49.0, -30.0, 94.0, -27.5, 94.0, -2.5, 49.0, 0.0};
  simulate(design);
  ASSERT_TRUE(check_design(design).ok());
  Pattern source = load_pattern(write_picture("thin_glue_source", [](double x, double y) { return std::abs(x) <= 5 && std::abs(y) <= 5; }));
  Pattern target = load_pattern(write_picture("thin_glue_target", [](double x, double y) { return std::abs(x) <= 5 && std::abs(y) <= 5; }));
  PageOptions page;
  page.margin_mm = 5.0;
  place_on_page(source, target, page);
  const Design whole = design;
  const RefineOptions options;
  refine(design, source, target, options);
  const auto piece_of = [](const Design& d) {
    return *std::find_if(d.mechanism.patches.begin(), d.mechanism.patches.end(),
                         [](const Patch& p) { return p.node == 1; });
  };
  const Patch before = piece_of(whole), after = piece_of(design);
  const Polygon2& host = design.mechanism.patches[static_cast<size_t>(after.glued_to)].polygon;
  const double overlap = overlap_area(before.polygon, whole.mechanism.patches[static_cast<size_t>(before.glued_to)].polygon);
  ASSERT_GT(overlap, 20.0);
  EXPECT_GE(overlap_area(after.polygon, host) + 1e-6, overlap);
  // About 30 mm along the host by 1 + 3 mm: far less than the 1240 mm^2 it had.
  EXPECT_LT(area(after.polygon), 0.2 * area(before.polygon));
  EXPECT_TRUE(check_design(design).ok());
}

TEST(Refinement, LeavesNoStripNarrowerThanAKnifeCuts) {
  // The redundant bands cut away leave hinge strips, and the bridges that
  // join a patch's parts: none of them narrower than a knife cuts.
  Narrow n;
  const RefineOptions options;
  refine(n.design, n.source, n.target, options);
  for (const Patch& p : n.design.mechanism.patches) {
    if (p.role == PatchRole::Tab) continue;
    // Every paper point lies in a square of nearly the minimum strip width
    // that is all paper (pm_root's hinges run along x, so its strips and
    // bridges are axis-aligned here).
    const double h = 0.4 * options.craft.min_strip_mm;
    auto all_paper = [&](double cx, double cy) {
      for (double dy = -h; dy <= h + 1e-9; dy += h / 2)
        for (double dx = -h; dx <= h + 1e-9; dx += h / 2)
          if (!in_polygon(p.polygon, cx + dx, cy + dy)) return false;
      return true;
    };
    Eigen::AlignedBox2d box;
    for (const Vec2& v : p.polygon) box.extend(v);
    int narrow = 0;
    for (double y = box.min().y() + 0.25; y < box.max().y(); y += 1.0)
      for (double x = box.min().x() + 0.25; x < box.max().x(); x += 1.0) {
        if (!in_polygon(p.polygon, x, y)) continue;
        bool in_a_wide_part = false;
        for (double cy = y - h; cy <= y + h + 1e-9 && !in_a_wide_part; cy += h / 8)
          for (double cx = x - h; cx <= x + h + 1e-9 && !in_a_wide_part; cx += h / 8) in_a_wide_part = all_paper(cx, cy);
        narrow += !in_a_wide_part;
      }
    EXPECT_EQ(narrow, 0) << "patch " << p.id << ": points of paper in no strip as wide as a knife cuts";
  }
}

// A solved balloon-to-rocket design, unrefined, and its pictures.
struct SolvedBalloonRocket {
  Design design = read_design(fixture_path("refine_folded_spike"), Derived::Recompute);
  Pattern source = load_pattern(std::string(POPUP_SOURCE_DIR) + "/blend_samples/pictures/balloon.png");
  Pattern target = load_pattern(std::string(POPUP_SOURCE_DIR) + "/blend_samples/pictures/rocket.png");
  SolvedBalloonRocket() {
    simulate(design);
    place_on_page(source, target);
  }
};

TEST(Refinement, CutsEveryPatchOfASolvedDesign) {
  // Snapping the cut outlines onto their patches once folded a vertex back
  // past its neighbour by a fraction of a micrometre; three patches were
  // then kept whole as "crossing themselves", 844 mm^2 of redundant paper
  // among them.
  SolvedBalloonRocket solved;
  Design& design = solved.design;
  const RefinementReport report = refine(design, solved.source, solved.target);
  for (const auto& kept : report.kept_whole) ADD_FAILURE() << "kept whole: " << kept.why;
  EXPECT_GE(report.cropped_patches.size(), 8u);
  EXPECT_LT(report.after.redundant[1], 0.8 * report.before.redundant[1]);
}

TEST(Refinement, KeepsAHingeThatEndsOnACornerRoundingMoved) {
  // A solved heart-to-rose design, unrefined: the cut of its V-fold's
  // coupler moved the corner where a hinge ends 0.05 mm along the next
  // edge, the hinge no longer ran along the outline, and the coupler was
  // kept whole.
  Design design = read_design(fixture_path("refine_hinge_at_corner"), Derived::Recompute);
  simulate(design);
  Pattern source = load_pattern(std::string(POPUP_SOURCE_DIR) + "/blend_samples/pictures/heart.png");
  Pattern target = load_pattern(std::string(POPUP_SOURCE_DIR) + "/blend_samples/pictures/rose.png");
  place_on_page(source, target);
  const RefinementReport report = refine(design, source, target);
  for (const auto& kept : report.kept_whole) ADD_FAILURE() << "kept whole: " << kept.why;
  const auto& cropped = report.cropped_patches;
  EXPECT_NE(std::find(cropped.begin(), cropped.end(), 2), cropped.end());
}

double distance_to(const Vec2& p, const Vec2& a, const Vec2& b) {
  const double t = std::clamp((p - a).dot(b - a) / std::max((b - a).squaredNorm(), 1e-300), 0.0, 1.0);
  return (a + t * (b - a) - p).norm();
}

// Points of the polygon that no disc of at least `radius` lying inside it
// covers, farther than `spare` from every segment of `exempt`: a
// morphological opening, on a grid of disc centres, written here so that it
// shares nothing with the Clipper offsets refinement cuts with.
int points_in_no_disc(const Polygon2& polygon, double radius, const std::vector<std::array<Vec2, 2>>& exempt,
                      double spare) {
  constexpr double kStep = 0.5;  // between disc centres
  // Within this of a disc is covered: discs off the grid's centres, and a
  // square corner (which no disc reaches, and a knife cuts as well).
  constexpr double kSlack = 0.75;
  const size_t n = polygon.size();
  Eigen::AlignedBox2d box;
  for (const Vec2& v : polygon) box.extend(v);
  const int columns = static_cast<int>(box.sizes().x() / kStep) + 1, rows = static_cast<int>(box.sizes().y() / kStep) + 1;
  auto at = [&](int column, int row) { return Vec2(box.min() + kStep * Vec2(double(column), double(row))); };
  // Each centre's largest disc inside the polygon (0 outside it).
  std::vector<double> depth(static_cast<size_t>(columns * rows), 0.0);
  for (int row = 0; row < rows; ++row)
    for (int column = 0; column < columns; ++column) {
      const Vec2 c = at(column, row);
      if (!in_polygon(polygon, c.x(), c.y())) continue;
      double d = 1e300;
      for (size_t i = 0; i < n; ++i) d = std::min(d, distance_to(c, polygon[i], polygon[(i + 1) % n]));
      depth[static_cast<size_t>(row * columns + column)] = d;
    }
  // The grid's points, and points just inside every edge: a needle thinner
  // than the grid's step holds none of the grid's.
  std::vector<Vec2> samples;
  for (int row = 0; row < rows; ++row)
    for (int column = 0; column < columns; ++column) samples.push_back(at(column, row));
  for (size_t i = 0; i < n; ++i) {
    const Vec2 &a = polygon[i], &b = polygon[(i + 1) % n];
    const double length = (b - a).norm();
    if (length < 1e-9) continue;
    const Vec2 inward = Vec2(-(b - a).y(), (b - a).x()) / length * 0.02;  // counter-clockwise outlines
    for (double along = 0.0; along < length; along += 0.25) samples.push_back(a + (b - a) * (along / length) + inward);
  }
  // A point in a large disc is in a disc of `radius` inside that one, whose
  // centre is at most twice `radius` away: no need to look farther.
  const int reach = static_cast<int>(std::ceil((2 * radius + kSlack) / kStep)) + 1;
  int thin = 0;
  for (const Vec2& p : samples) {
    if (!in_polygon(polygon, p.x(), p.y())) continue;
    if (std::any_of(exempt.begin(), exempt.end(), [&](const auto& e) { return distance_to(p, e[0], e[1]) < spare; }))
      continue;
    const int column = static_cast<int>(std::lround((p.x() - box.min().x()) / kStep));
    const int row = static_cast<int>(std::lround((p.y() - box.min().y()) / kStep));
    bool covered = false;
    for (int dy = -reach; dy <= reach && !covered; ++dy)
      for (int dx = -reach; dx <= reach && !covered; ++dx) {
        const int r = row + dy, c = column + dx;
        if (r < 0 || c < 0 || r >= rows || c >= columns) continue;
        const double d = depth[static_cast<size_t>(r * columns + c)];
        covered = d >= radius && (at(c, r) - p).norm() <= d + kSlack;
      }
    thin += !covered;
  }
  return thin;
}

TEST(Refinement, LeavesNoSliverOnASolvedDesign) {
  // What the reader sees and the glue are cut to what a knife can follow:
  // no part of a cut patch is narrower, but along its hinges and slits (that
  // paper is kept whole, and a hinge may end in a sharp corner).
  SolvedBalloonRocket solved;
  Design& design = solved.design;
  const Mechanism whole = design.mechanism;
  const RefineOptions options;
  const RefinementReport report = refine(design, solved.source, solved.target, options);
  ASSERT_GE(report.cropped_patches.size(), 8u);
  for (int id : report.cropped_patches) {
    const Patch& cut = design.mechanism.patches[static_cast<size_t>(id)];
    std::vector<std::array<Vec2, 2>> kept_whole;
    for (const Hinge& h : whole.hinges)
      if (h.patches[0] == id || h.patches[1] == id) kept_whole.push_back({h.line[0], h.line[1]});
    for (const Slit& s : whole.slits)
      if (s.patch == id) kept_whole.push_back({s.line[0], s.line[1]});
    EXPECT_EQ(points_in_no_disc(cut.polygon, 0.4 * options.craft.min_strip_mm, kept_whole, 2 * options.craft.min_strip_mm), 0)
        << patch_name(whole.patches[static_cast<size_t>(id)]) << ": paper narrower than a knife cuts";
  }
}

// The seen paper that shows one picture only (it lands outside the other
// picture in the other state) over paper inside both pictures, in mm^2 of
// both flat states: refinement cuts it, so that the paper under it shows
// the picture instead. Layers from the poses just inside the motion, on
// the test's own 0.5 mm grid.
double one_picture_paper_over_both(const Mechanism& m, const Pattern* const pictures[2]) {
  double found = 0.0;
  for (int state = 0; state < 2; ++state) {
    const std::vector<Pose> here = patch_poses(m, static_cast<double>(state));
    const std::vector<Pose> there = patch_poses(m, static_cast<double>(1 - state));
    const std::vector<Pose> near = patch_poses(m, state == 0 ? 0.01 : 0.99);
    for (int row = 0; row < kGridCells; ++row)
      for (int column = 0; column < kGridCells; ++column) {
        const Vec2 cell(kGridFrom + kCellMm * column, kGridFrom + kCellMm * row);
        if (!pictures[state]->inside(cell)) continue;
        double top_z = -1e300;
        bool top_one_picture = false, both_below = false;
        std::vector<std::pair<double, bool>> layers;  // height, inside both pictures
        for (const Patch& p : m.patches) {
          if (p.role == PatchRole::Tab) continue;
          const size_t id = static_cast<size_t>(p.id);
          const Vec3 frame = here[id].inverse() * Vec3(cell.x(), cell.y(), 0.0);
          if (!in_polygon(p.polygon, frame.x(), frame.y())) continue;
          const bool lands_inside = pictures[1 - state]->inside((there[id] * frame).head<2>());
          layers.emplace_back((near[id] * frame).z(), lands_inside);
        }
        for (const auto& [z, both] : layers)
          if (z > top_z) top_z = z, top_one_picture = !both;
        for (const auto& [z, both] : layers) both_below = both_below || (both && z < top_z);
        if (top_one_picture && both_below) found += kCellMm * kCellMm;
      }
  }
  return found;
}

TEST(Refinement, CutsPaperThatShowsOnePictureOnlyOverPaperInsideBoth) {
  // On square-to-disk such paper was nearly all kept (1,450 of 1,510 mm^2):
  // the cut was taken from a region whose boundary touches itself at a
  // vertex, and CGAL refused that part of it. What stays (about 470 mm^2)
  // is kept for other reasons: hinge strips, glue, what a knife can cut.
  Design design = read_design(fixture_path("solved_square_disk"), Derived::Recompute);
  design.outlines.clear();
  simulate(design);
  Pattern source = load_pattern(std::string(POPUP_SOURCE_DIR) + "/blend_samples/pictures/square.png");
  Pattern target = load_pattern(std::string(POPUP_SOURCE_DIR) + "/blend_samples/pictures/disk.png");
  place_on_page(source, target);
  const Pattern* pictures[2] = {&source, &target};
  const double before = one_picture_paper_over_both(design.mechanism, pictures);
  refine(design, source, target);
  const double after = one_picture_paper_over_both(design.mechanism, pictures);
  EXPECT_GT(before, 1000.0);
  EXPECT_LT(after, 0.5 * before);
}

// Distance from (x, y) to the polygon's paper: 0 inside it.
double distance_to_paper(const Polygon2& polygon, const Vec2& q) {
  if (in_polygon(polygon, q.x(), q.y())) return 0.0;
  double best = 1e300;
  for (size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Vec2 a = polygon[j], e = polygon[i] - polygon[j];
    const double t = std::clamp((q - a).dot(e) / e.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + t * e - q).norm());
  }
  return best;
}

// A solved fixture as the search left it, before refinement, and its pictures.
struct Unrefined {
  Design design;
  Pattern source, target;
};

Unrefined unrefined(const std::string& from, const std::string& to) {
  Unrefined u{read_design(fixture_path("solved_" + from + "_" + to), Derived::Recompute), {}, {}};
  u.design.outlines.clear();
  simulate(u.design);
  u.source = load_pattern(std::string(POPUP_SOURCE_DIR) + "/blend_samples/pictures/" + from + ".png");
  u.target = load_pattern(std::string(POPUP_SOURCE_DIR) + "/blend_samples/pictures/" + to + ".png");
  place_on_page(u.source, u.target);
  return u;
}

TEST(Refinement, AShortenedHingeLeavesNoNotchBetweenItsPatches) {
  // Solved designs, unrefined. Past the stretch a hinge keeps, the paper of
  // its two patches must leave the hinge's line at least a notch's width
  // apart: a knife cannot turn in a narrower gap between them.
  const RefineOptions options;
  int shortened = 0;
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"balloon", "rocket"}, {"car", "robot"}, {"egg", "chick"}, {"heart", "rose"}, {"disk", "triangle"}}) {
    auto [design, source, target] = unrefined(from, to);
    const Mechanism whole = design.mechanism;
    refine(design, source, target, options);
    const Mechanism& m = design.mechanism;
    for (const Hinge& h : m.hinges) {
      const Hinge& tree = whole.hinges[static_cast<size_t>(h.id)];
      const double length = (tree.line[1] - tree.line[0]).norm();
      const Vec2 d = (tree.line[1] - tree.line[0]) / length;
      const double lo = d.dot(h.line[0] - tree.line[0]), hi = d.dot(h.line[1] - tree.line[0]);
      if (hi - lo > length - 1e-6) continue;
      ++shortened;
      EXPECT_GE(hi - lo, options.craft.min_hinge_mm - 1e-6) << from << " hinge " << h.id;
      for (double s = 0.0; s <= length; s += 0.25) {
        if (s > lo - options.craft.min_notch_mm && s < hi + options.craft.min_notch_mm) continue;
        const Vec2 q = tree.line[0] + s * d;
        const double gap = distance_to_paper(m.patches[static_cast<size_t>(h.patches[0])].polygon, q) +
                           distance_to_paper(m.patches[static_cast<size_t>(h.patches[1])].polygon, q);
        EXPECT_GE(gap, options.craft.min_notch_mm - 0.05) << from << " hinge " << h.id << " at " << s << " mm";
      }
    }
  }
  // Most hinges run where their patches need paper all along: 5 of these
  // designs' hinges are shortened.
  EXPECT_GE(shortened, 4);
}

// A slide must still run along all of its hinge, and at every state of the
// motion its paper must cross its slit, with paper on both sides: a slide
// that leaves its slit cannot find it again.
void expect_through_its_slit(const Mechanism& m, const Slider& slider, const std::string& design) {
  const Polygon2& paper = m.patches[static_cast<size_t>(slider.patch)].polygon;
  const Vec2 up = slider.towards_slit;
  for (double x = slider.hinge_start + 0.25; x < slider.hinge_end; x += 0.5) {
    const Vec2 q = slider.hinge_line.at(x) + 0.5 * up;
    EXPECT_TRUE(in_polygon(paper, q.x(), q.y())) << design << ": slide " << slider.patch << " left its hinge at " << x;
  }
  const Slit& slit = *std::find_if(m.slits.begin(), m.slits.end(), [&](const Slit& s) { return s.slide_patch == slider.patch; });
  constexpr std::array<double, 3> kBeforeOnAndPast = {-2.0, 0.0, 2.0};
  for (int k = 1; k < 40; ++k) {
    const std::vector<Pose> poses = patch_poses(m, k / 40.0);
    const Pose to_slide = poses[static_cast<size_t>(slider.patch)].inverse() * poses[static_cast<size_t>(slit.patch)];
    bool through = false;
    for (int j = 0; j <= 100 && !through; ++j) {
      const Vec2 on_slit = slit.line[0] + (slit.line[1] - slit.line[0]) * (j / 100.0);
      const Vec3 q = to_slide * Vec3(on_slit.x(), on_slit.y(), 0.0);
      ASSERT_NEAR(q.z(), 0.0, 1e-6);
      through = std::all_of(kBeforeOnAndPast.begin(), kBeforeOnAndPast.end(), [&](double along) {
        const Vec2 p = q.head<2>() + along * up;
        return in_polygon(paper, p.x(), p.y());
      });
    }
    EXPECT_TRUE(through) << design << ": slide " << slider.patch << " is not through its slit at t = " << k / 40.0;
  }
}

TEST(Refinement, ASlideThatShowsNothingKeepsAStripThroughItsSlit) {
  // sm_on_pm's slide spans |x| <= 20: pictures of x >= 25 need none of it.
  Design design = example("sm_on_pm");
  simulate(design);
  Pattern source = load_pattern(write_picture("refine_slide_source", [](double x, double y) {
    return x >= 25 && x <= 50 && y >= -40 && y <= 40;
  }));
  Pattern target = load_pattern(write_picture("refine_slide_target", [](double x, double y) {
    return x >= 25 && x <= 50 && y >= -70 && y <= 10;
  }));
  PageOptions page;
  page.margin_mm = 5.0;
  place_on_page(source, target, page);
  const Mechanism whole = design.mechanism;
  const RefinementReport report = refine(design, source, target, RefineOptions{});
  ASSERT_TRUE(check_design(design).ok());
  const Mechanism& m = design.mechanism;
  ASSERT_EQ(m.sliders.size(), 1u);
  const Slider& slider = m.sliders.front();
  EXPECT_TRUE(std::count(report.cropped_patches.begin(), report.cropped_patches.end(), slider.patch));
  // Its hinge's strip and one strip from there through the slit: under a
  // third of its 40 x 50 mm.
  EXPECT_LT(area(m.patches[static_cast<size_t>(slider.patch)].polygon),
            area(whole.patches[static_cast<size_t>(slider.patch)].polygon) / 3.0);
  expect_through_its_slit(m, slider, "sm_on_pm");
}

TEST(Refinement, ASlideIsCutToWhatItShowsAndStaysThroughItsSlit) {
  int cut = 0, slides = 0;
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"car", "robot"}, {"egg", "chick"}, {"disk", "triangle"}, {"square", "disk"}, {"square", "triangle"}}) {
    auto [design, source, target] = unrefined(from, to);
    const Mechanism whole = design.mechanism;
    refine(design, source, target, RefineOptions{});
    ASSERT_TRUE(check_design(design).ok()) << from;
    for (const Slider& slider : design.mechanism.sliders) {
      ++slides;
      const double before = area(whole.patches[static_cast<size_t>(slider.patch)].polygon);
      cut += area(design.mechanism.patches[static_cast<size_t>(slider.patch)].polygon) < before - 1.0;
      expect_through_its_slit(design.mechanism, slider, from + " to " + to);
    }
  }
  EXPECT_EQ(slides, 7);
  EXPECT_GE(cut, 5) << "of " << slides;
}

}  // namespace
}  // namespace popup::testing
