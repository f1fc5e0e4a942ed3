// Patch refinement (paper 4.3): what is cut, what is always kept, and that
// the refined design still works.
#include "popup/refinement.h"

#include "popup/collision.h"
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

TEST(Refinement, CutsThePaperOutsideBothPicturesAndNothingElse) {
  Narrow n;
  const Design whole = n.design;
  const RefinementReport report = refine(n.design, n.source, n.target);
  ASSERT_FALSE(report.undone) << report.undone_why;
  // The three moving patches of the root are cut; the ground (the page) and the tab are not.
  EXPECT_EQ(report.cropped_patches, (std::vector<int>{1, 2, 3}));
  for (const Patch& p : n.design.mechanism.patches) {
    if (p.role != PatchRole::Ground && p.role != PatchRole::Tab) continue;
    EXPECT_NEAR(area(p.polygon), area(whole.mechanism.patches[static_cast<size_t>(p.id)].polygon), 1e-9);
  }
  for (int s = 0; s < 2; ++s) {
    // The ground is the page and keeps its 2 x 20 x 50 mm^2 outside the
    // pictures; of the rest (about 1300 mm^2), only the hinge strips stay.
    EXPECT_LT(report.after.redundant[s], report.before.redundant[s] - 800.0) << "state " << s;
    // Never at the cost of the picture: nothing that showed it is gone.
    EXPECT_LE(report.after.unrepresented[s], report.before.unrepresented[s] + 1e-6) << "state " << s;
  }
  EXPECT_GT(report.removed_mm2, 1000.0);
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
      // Points just inside the patch along the whole hinge are still paper.
      for (double s = 0.0; s <= 1.0; s += 0.125) {
        const Vec2 q = h.line[0] + s * (h.line[1] - h.line[0]);
        EXPECT_TRUE(inside_or_on(p.polygon, q, 1e-6)) << "hinge " << h.id << " patch " << p.id;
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
  EXPECT_EQ(back.outlines.size(), 3u);
  EXPECT_NEAR(area(back.mechanism.patches[2].polygon), area(m.patches[2].polygon), 1e-9);
  EXPECT_EQ(back.refinement["cropped_patches"].size(), 3u);
}

TEST(Refinement, PicturesCoveringEveryPatchCutNothing) {
  Narrow n(60.0);
  const RefinementReport report = refine(n.design, n.source, n.target);
  EXPECT_TRUE(report.cropped_patches.empty());
  EXPECT_TRUE(n.design.outlines.empty());
  EXPECT_EQ(report.removed_mm2, 0.0);
}

TEST(Refinement, KeepsTheGlueOfEveryGluedPatch) {
  // ep_on_pm: extended patches glued onto the root; pictures far narrower
  // than the paper still leave every glued patch its whole glue area.
  Design design = example("ep_on_pm");
  simulate(design);
  const Design whole = design;
  Pattern source = load_pattern(write_picture("glue_source", [](double x, double y) { return std::abs(x) <= 5 && std::abs(y) <= 5; }));
  Pattern target = load_pattern(write_picture("glue_target", [](double x, double y) { return std::abs(x) <= 5 && std::abs(y) <= 5; }));
  PageOptions page;
  page.margin_mm = 5.0;
  place_on_page(source, target, page);
  const RefinementReport report = refine(design, source, target);
  ASSERT_FALSE(report.undone) << report.undone_why;
  ASSERT_FALSE(report.cropped_patches.empty());
  for (const Patch& p : design.mechanism.patches) {
    if (p.glued_to < 0) continue;
    // Each corner of the original glued patch that lay on its base still
    // lies on paper of both (the glue region is intact).
    const Patch& was = whole.mechanism.patches[static_cast<size_t>(p.id)];
    const Patch& base_was = whole.mechanism.patches[static_cast<size_t>(p.glued_to)];
    const Patch& base = design.mechanism.patches[static_cast<size_t>(p.glued_to)];
    for (const Vec2& v : was.polygon)
      if (inside_or_on(base_was.polygon, v, 1e-6)) {
        EXPECT_TRUE(inside_or_on(p.polygon, v, 1e-6)) << "patch " << p.id;
        EXPECT_TRUE(inside_or_on(base.polygon, v, 1e-6)) << "base " << base.id << " of patch " << p.id;
      }
  }
}

}  // namespace
}  // namespace popup::testing
