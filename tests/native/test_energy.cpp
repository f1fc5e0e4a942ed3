// The paper's energy on cases worked out by hand. pm_root without its tab
// covers x in [-50, 50] and y in [-40, 40] at t = 0, y in [-70, 10] at t = 1;
// its patches add up to 16000 mm^2 (T1 5000, T2 3000, T3 5000, T4 3000).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "popup/energy.h"
#include "support.h"

namespace popup {
namespace {

constexpr double kPatchArea = 16000.0;

struct Fixture {
  Pattern source, target;
  Fixture(const std::function<bool(double, double)>& s, const std::function<bool(double, double)>& t, const char* tag) {
    source = load_pattern(testing::write_picture(std::string(tag) + "_source", s));
    target = load_pattern(testing::write_picture(std::string(tag) + "_target", t));
    PageOptions page;
    page.margin_mm = 5.0;
    place_on_page(source, target, page);
  }
};

Mechanism bare(const std::string& example) {
  LinkageTree tree = testing::example(example).tree;
  tree.pull_tab.enabled = false;
  return build_mechanism(tree);
}

EnergyOptions fine() {
  EnergyOptions o;
  o.raster_mm = 0.25;
  o.collision.max_step_mm = 0.5;
  return o;
}

auto rectangle(double x0, double y0, double x1, double y1) {
  return [=](double x, double y) { return x >= x0 && x <= x1 && y >= y0 && y <= y1; };
}

TEST(Energy, MatchingShapesCostNoArea) {
  const Fixture f(rectangle(-50, -40, 50, 40), rectangle(-50, -70, 50, 10), "same");
  const EnergyTerms e = EnergyModel(f.source, f.target, fine()).evaluate(bare("pm_root"));
  ASSERT_TRUE(e.valid && e.complete && e.collision_free);
  EXPECT_NEAR(e.Ea, 0.0, 0.002);
  for (int s = 0; s < 2; ++s) {
    EXPECT_NEAR(e.redundant[s], 0.0, 0.002);
    EXPECT_NEAR(e.unrepresented[s], 0.0, 0.002);
  }
  EXPECT_LT(e.Ec, 0.02);
}

TEST(Energy, DiskAgainstRectangleGivesTheAreasComputedByHand) {
  // Source: a disk of radius 50 at the origin against the rectangle
  // |x| <= 50, |y| <= 40: the rectangle loses two caps beyond |y| = 40.
  const double cap = 2500.0 * std::acos(0.8) - 40.0 * 30.0;
  const double disk = kPi * 2500.0;
  const Fixture f([](double x, double y) { return x * x + y * y <= 2500.0; }, rectangle(-50, -70, 50, 10), "disk");
  const EnergyTerms e = EnergyModel(f.source, f.target, fine()).evaluate(bare("pm_root"));
  ASSERT_TRUE(e.valid && e.complete);
  const double unrepresented = 2.0 * cap / kPatchArea;
  const double redundant = (8000.0 - (disk - 2.0 * cap)) / kPatchArea;
  EXPECT_NEAR(e.unrepresented[0], unrepresented, 0.004);
  EXPECT_NEAR(e.redundant[0], redundant, 0.004);
  EXPECT_NEAR(e.unrepresented[1], 0.0, 0.002);
  EXPECT_NEAR(e.redundant[1], 0.0, 0.002);
  EXPECT_NEAR(e.Ea, 0.1 * redundant + 0.9 * unrepresented, 0.004);
  EXPECT_NEAR(e.E, 0.4 * (e.Ec + e.Ea) + 0.6 * e.Ef, 1e-12);
}

TEST(Energy, FlipTermPenalisesTheCouplerThatShowsTheSameFaceTwice) {
  // T2 shows its front at t = 0 and flips; T4 shows its back at t = 1; the
  // coupler T3 shows its front in both states over all of its 5000 mm^2.
  const Fixture f(rectangle(-50, -40, 50, 40), rectangle(-50, -70, 50, 10), "flip");
  const EnergyTerms e = EnergyModel(f.source, f.target, fine()).evaluate(bare("pm_root"));
  EXPECT_NEAR(e.Ef, 5000.0 / kPatchArea, 0.005);
}

TEST(Energy, SeenFlipCountsTheSameFaceTwiceOnlyWhereAPictureShowsIt) {
  // The coupler (x in [-50, 50], y in [-10, 40] at t = 0, translated to
  // y in [-70, -20] at t = 1) shows its front in both states. Under Seen
  // the flip term counts it only where it lies inside a picture in either
  // state, as a share of the pictures' mean area: paper seen outside both
  // is refinement's to cut, and no one reads a print on it.
  auto without = [](auto picture, double x0, double y0, double x1, double y1) {
    return [=](double x, double y) { return picture(x, y) && !(x > x0 && x < x1 && y > y0 && y < y1); };
  };
  const auto source = rectangle(-50, -40, 50, 40), target = rectangle(-50, -70, 50, 10);
  EnergyOptions seen = fine();
  seen.objective = Objective::Seen;
  // Its half x > 0 lies outside both pictures: only the other half counts.
  const Fixture outside(without(source, 0, -10, 60, 50), without(target, 0, -80, 60, -20), "seen_flip_out");
  const EnergyTerms e = EnergyModel(outside.source, outside.target, seen).evaluate(bare("pm_root"));
  ASSERT_TRUE(e.valid && e.complete);
  EXPECT_NEAR(e.Ef, 5000.0 / kPatchArea, 0.005);  // the published term counts all of it
  EXPECT_NEAR(e.seen_flip, 2500.0 / 5500.0, 0.005);
  // Inside the first picture, outside the second: it still counts (the
  // second state shows the first picture's print there).
  const Fixture once(source, without(target, 0, -80, 60, -20), "seen_flip_once");
  const EnergyTerms o = EnergyModel(once.source, once.target, seen).evaluate(bare("pm_root"));
  EXPECT_NEAR(o.seen_flip, 5000.0 / 6750.0, 0.005);
  EXPECT_NEAR(o.objective, seen_objective(o.seen_flip, o.seen_iou, seen), 1e-12);
}

TEST(Energy, SeenIouKeepsOnlyRedundantPaperTheOtherPictureShows) {
  // The source lacks the band 25 < y < 35. At t = 0 the coupler covers it
  // over the rocker T4; at t = 1 the coupler's band lies at -35 < y < -25
  // and T4's, flipped about y = 10, at -15 < y < -5, both seen there and
  // away from their hinges.
  auto without_band = [](auto picture, double y0, double y1) {
    return [=](double x, double y) { return picture(x, y) && !(y > y0 && y < y1); };
  };
  const auto source = without_band(rectangle(-50, -40, 50, 40), 25, 35);
  EnergyOptions seen = fine();
  seen.objective = Objective::Seen;
  // The target shows the band: refinement keeps it, the first state's IoU
  // stays 7000 / 8000.
  const Fixture shown(source, rectangle(-50, -70, 50, 10), "seen_iou_shown");
  const EnergyTerms s = EnergyModel(shown.source, shown.target, seen).evaluate(bare("pm_root"));
  ASSERT_TRUE(s.valid && s.complete);
  EXPECT_NEAR(s.seen_iou[0], 0.875, 0.01);
  EXPECT_NEAR(s.seen_iou[1], 1.0, 0.01);
  // The target shows the coupler's band but not T4's: T4 alone keeps it.
  const auto target = without_band(rectangle(-50, -70, 50, 10), -35, -25);
  const Fixture under(source, target, "seen_iou_under");
  const EnergyTerms u = EnergyModel(under.source, under.target, seen).evaluate(bare("pm_root"));
  EXPECT_NEAR(u.seen_iou[0], 0.875, 0.01);
  EXPECT_NEAR(u.seen_iou[1], 1.0, 0.01);
  // Neither layer's band shows in the target: refinement cuts it in both
  // states, where the published Ea counts it.
  const Fixture hidden(source, without_band(target, -15, -5), "seen_iou_hidden");
  const EnergyTerms h = EnergyModel(hidden.source, hidden.target, seen).evaluate(bare("pm_root"));
  EXPECT_NEAR(h.seen_iou[0], 1.0, 0.01);
  EXPECT_NEAR(h.seen_iou[1], 1.0, 0.01);
  EXPECT_NEAR(h.redundant[0], 1000.0 / kPatchArea, 0.005);
  EXPECT_NEAR(h.redundant[1], 2000.0 / kPatchArea, 0.005);
}

TEST(Energy, RockersThatFlipAreNotPenalised) {
  // A VM root's visible patches: the flip term is the area of patches seen
  // front up in both states, never more than the coupler's share.
  const Fixture f(rectangle(-95, -95, 95, 95), rectangle(-95, -95, 95, 95), "vm");
  const Mechanism m = bare("vm_root");
  const EnergyTerms e = EnergyModel(f.source, f.target, fine()).evaluate(m);
  ASSERT_TRUE(e.valid);
  double total = 0.0, coupler = 0.0;
  for (const Patch& p : m.patches) {
    total += std::abs(signed_area(p.polygon));
    if (p.node == 0 && p.index == 3) coupler = std::abs(signed_area(p.polygon));
  }
  EXPECT_GT(e.Ef, 0.0);
  EXPECT_LE(e.Ef, coupler / total + 0.005);
}

TEST(Energy, CollidingDesignsScoreAboveEveryCollisionFreeOne) {
  const Fixture f(rectangle(-60, -60, 60, 60), rectangle(-60, -90, 60, 30), "collide");
  LinkageTree tree = read_design(testing::fixture_path("coupler_crossing")).tree;
  tree.pull_tab.enabled = false;
  const EnergyModel model(f.source, f.target, fine());
  const EnergyTerms colliding = model.evaluate(build_mechanism(tree));
  EXPECT_FALSE(colliding.collision_free);
  EXPECT_GE(colliding.E, kCollisionPenalty);
  const EnergyTerms free = model.evaluate(bare("pm_root"));
  EXPECT_TRUE(free.collision_free);
  EXPECT_LT(free.E, colliding.E);
}

TEST(Energy, StopsEarlyOnlyWhenTheBoundCannotBeBeaten) {
  const Fixture f(rectangle(-50, -40, 50, 40), rectangle(-50, -70, 50, 10), "bound");
  const EnergyModel model(f.source, f.target, fine());
  const EnergyTerms full = model.evaluate(bare("pm_root"));
  const EnergyTerms cut = model.evaluate(bare("pm_root"), 0.5 * full.E);
  EXPECT_FALSE(cut.complete);
  EXPECT_LE(cut.E, full.E + 1e-12);
  EXPECT_GE(cut.E, 0.5 * full.E);
  const EnergyTerms loose = model.evaluate(bare("pm_root"), 2.0 * full.E);
  EXPECT_TRUE(loose.complete);
  EXPECT_DOUBLE_EQ(loose.E, full.E);
}

TEST(Energy, LeavesTheSecondOutlineOutWhenTheFirstReachesTheBound) {
  const Fixture f(rectangle(-50, -40, 50, 40), rectangle(-50, -70, 50, 10), "bound");
  const EnergyModel model(f.source, f.target, fine());
  const Mechanism m = bare("pm_root");
  const EnergyTerms full = model.evaluate(m);
  ASSERT_TRUE(full.complete);
  // The shape cost of the first flat state alone, as evaluate makes it.
  FlatLayout layouts[2];
  double cell_area = 0.0;
  EnergyTerms unused;
  ASSERT_TRUE(model.flat_layouts(m, layouts, cell_area, unused));
  const VisibilityRaster first = visibility(layouts[0], model.options().raster_mm, model.grid_bounds());
  const double first_cost = shape_context_cost(*model.describe_covered(first), model.pattern_descriptor(0));
  ASSERT_LT(first_cost, full.Ec);
  const double ls = model.options().shape_weight;
  const double after_first = full.E - ls * (full.Ec - first_cost);
  const EnergyTerms cut = model.evaluate(m, after_first);
  EXPECT_FALSE(cut.complete);
  EXPECT_DOUBLE_EQ(cut.Ec, first_cost);
  EXPECT_NEAR(cut.E, after_first, 1e-12);
  // A bound just above it lets the second state count.
  const EnergyTerms on = model.evaluate(m, after_first + 1e-9);
  EXPECT_DOUBLE_EQ(on.Ec, full.Ec);
}

TEST(Energy, DesignsLeavingThePicturesFrameAreInvalid) {
  // Small pictures: the 100 mm wide root reaches far outside their frame.
  const Fixture f(rectangle(-20, -20, 20, 20), rectangle(-20, -20, 20, 20), "small");
  const EnergyTerms e = EnergyModel(f.source, f.target, fine()).evaluate(bare("pm_root"));
  EXPECT_FALSE(e.valid);
  EXPECT_GE(e.E, kInvalidEnergy);
}

}  // namespace
}  // namespace popup
