// Patch refinement (paper 4.3): what is cut, what is always kept, and that
// the refined design still works.
#include "popup/refinement.h"

#include <algorithm>
#include <cmath>

#include "popup/blueprint.h"
#include "popup/collision.h"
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
struct SeenCells {
  long paper[2] = {0, 0};
  long in_picture[2] = {0, 0};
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
    for (double y = -104.75; y < 105; y += 0.5)
      for (double x = -104.75; x < 105; x += 0.5) {
        const bool covered = std::any_of(posed.begin(), posed.end(), [&](const Polygon2& q) { return in_polygon(q, x, y); });
        seen.paper[state] += covered;
        seen.in_picture[state] += covered && picture(state, x, y);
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
  EXPECT_NEAR(report.before.paper - report.after.paper, report.removed_mm2, 1e-6);
}

TEST(Refinement, KeepsAStripAlongEveryHingeAndTheDesignStillWorks) {
  Narrow n;
  const RefineOptions options;
  refine(n.design, n.source, n.target, options);
  const Mechanism& m = n.design.mechanism;
  for (const Hinge& h : m.hinges)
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

TEST(Refinement, HiddenPaperIsCutAndWhatIsSeenStays) {
  // Pictures covering the whole pop-up: nothing is redundant, but the paper
  // lying under other paper in both flat states is seen by no one.
  Narrow n(60.0);
  auto everywhere = [](int, double x, double y) { return std::abs(x) <= 60 && std::abs(y) <= 100; };
  const SeenCells before = seen_cells(n.design.mechanism, everywhere);
  const RefinementReport report = refine(n.design, n.source, n.target);
  EXPECT_FALSE(report.cropped_patches.empty());
  EXPECT_GT(report.removed_mm2, 100.0);
  const SeenCells after = seen_cells(n.design.mechanism, everywhere);
  for (int s = 0; s < 2; ++s) EXPECT_EQ(after.paper[s], before.paper[s]) << "state " << s;
}

TEST(Refinement, PaperSeenInsideAPictureIsNeverCut) {
  // Every example design, against two pictures that each cover part of it:
  // the picture each flat state shows keeps every cell of paper it had.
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
      EXPECT_EQ(after.in_picture[s], before.in_picture[s]) << name << " state " << s;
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

TEST(Refinement, CutsEveryPatchOfASolvedDesign) {
  // A solved balloon-to-rocket design, unrefined. Snapping the cut outlines
  // onto their patches once folded a vertex back past its neighbour by a
  // fraction of a micrometre; three patches were then kept whole as
  // "crossing themselves", 844 mm^2 of redundant paper among them.
  Design design = read_design(fixture_path("refine_folded_spike"), Derived::Recompute);
  simulate(design);
  const std::string pictures = std::string(POPUP_SOURCE_DIR) + "/blend_samples/pictures/";
  Pattern source = load_pattern(pictures + "balloon.png");
  Pattern target = load_pattern(pictures + "rocket.png");
  place_on_page(source, target);
  const RefinementReport report = refine(design, source, target);
  for (const auto& kept : report.kept_whole) ADD_FAILURE() << "kept whole: " << kept.why;
  EXPECT_GE(report.cropped_patches.size(), 8u);
  EXPECT_LT(report.after.redundant[1], 0.8 * report.before.redundant[1]);
}

}  // namespace
}  // namespace popup::testing
