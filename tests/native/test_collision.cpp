// Collision over the motion: designs that collide are caught, designs that
// don't are passed, and the design's own contacts are not collisions.
#include <gtest/gtest.h>

#include "popup/collision.h"
#include "support.h"

namespace popup {
namespace {

bool reports_pair(const CollisionReport& r, int a, int b) {
  for (const Collision& c : r.collisions)
    if ((c.patches[0] == a && c.patches[1] == b) || (c.patches[0] == b && c.patches[1] == a)) return true;
  return false;
}

TEST(Collision, ExamplesAreCollisionFreeWithThePageAsObstacle) {
  CollisionOptions options;
  options.ground_collision = true;
  options.max_step_mm = 0.5;
  for (const std::string& name : testing::example_names()) {
    const Design d = testing::example(name);
    const CollisionReport r = find_collisions(d.mechanism, options);
    EXPECT_TRUE(r.collision_free) << name << ":\n" << r.describe(d.mechanism);
    EXPECT_GT(r.samples, 64) << name;
  }
}

TEST(Collision, CouplerCrossingARockerIsCaught) {
  const Design d = read_design(testing::fixture_path("coupler_crossing"));
  const CollisionReport r = find_collisions(d.mechanism);
  ASSERT_FALSE(r.collision_free);
  const int root_t4 = testing::patch_of(d.mechanism, 0, 4).id;
  const int child_t3 = testing::patch_of(d.mechanism, 1, 3).id;
  EXPECT_TRUE(reports_pair(r, root_t4, child_t3)) << r.describe(d.mechanism);
  for (const Collision& c : r.collisions) {
    EXPECT_GT(c.first_t, 0.0);
    EXPECT_LT(c.last_t, 1.0);
    EXPECT_LE(c.first_t, c.last_t);
  }
  // Coarser sampling still sees it: the crossing is deep.
  CollisionOptions coarse;
  coarse.max_step_mm = 5.0;
  EXPECT_FALSE(find_collisions(d.mechanism, coarse).collision_free);
}

TEST(Collision, CouplersCrossingOnlyMidMotionAreCaught) {
  const Design d = read_design(testing::fixture_path("couplers_crossing"));
  const CollisionReport r = find_collisions(d.mechanism);
  ASSERT_FALSE(r.collision_free);
  const int root_t3 = testing::patch_of(d.mechanism, 0, 3).id;
  const int child_t3 = testing::patch_of(d.mechanism, 1, 3).id;
  ASSERT_TRUE(reports_pair(r, root_t3, child_t3)) << r.describe(d.mechanism);
  for (const Collision& c : r.collisions) {
    if (c.patches[0] != root_t3 || c.patches[1] != child_t3) continue;
    // Clear of each other near both flat states: only the sampling in between sees it.
    EXPECT_GT(c.first_t, 0.1);
    EXPECT_LT(c.last_t, 0.6);
  }
}

TEST(Collision, ChildSweepingUnderThePageIsCaughtOnlyWithThePageOption) {
  const Design d = read_design(testing::fixture_path("under_page"));
  CollisionOptions options;
  options.ground_collision = true;
  const CollisionReport with_page = find_collisions(d.mechanism, options);
  ASSERT_FALSE(with_page.collision_free);
  for (const Collision& c : with_page.collisions) {
    EXPECT_EQ(c.patches[1], -1);
    EXPECT_EQ(d.mechanism.patches[c.patches[0]].node, 1);
  }
  options.ground_collision = false;
  EXPECT_TRUE(find_collisions(d.mechanism, options).collision_free);
}

TEST(Collision, ExemptionsAreTheDesignedContactsOnly) {
  const Design d = testing::example("sm_on_pm");
  const Mechanism& m = d.mechanism;
  const auto exempt = exempt_body_pairs(m);
  const int t1 = testing::patch_of(m, 0, 1).body, t2 = testing::patch_of(m, 0, 2).body;
  const int t3 = testing::patch_of(m, 0, 3).body, t4 = testing::patch_of(m, 0, 4).body;
  const int slide = m.sliders[0].body;
  EXPECT_TRUE(exempt[t1][t2]);     // hinge h1
  EXPECT_TRUE(exempt[t3][t4]);     // hinge h3
  EXPECT_FALSE(exempt[t1][t3]);    // ground and coupler never share a line
  EXPECT_FALSE(exempt[t2][t4]);
  EXPECT_TRUE(exempt[slide][t1]);  // hinged on the ground
  EXPECT_FALSE(exempt[slide][t2]);
  EXPECT_FALSE(exempt[slide][t4]);
  // Through the slit: the slide patch and the coupler's own patch only.
  const int slide_patch = m.sliders[0].patch;
  EXPECT_TRUE(slit_pair(m, slide_patch, testing::patch_of(m, 0, 3).id));
  EXPECT_FALSE(slit_pair(m, slide_patch, testing::patch_of(m, 0, 2).id));
}

TEST(Collision, ASamplingCutShortRulesNothingOut) {
  const Design d = testing::example("pm_root");
  CollisionOptions options;
  options.max_samples = 80;  // far too few for 0.1 mm steps
  const CollisionReport cut = find_collisions(d.mechanism, options);
  EXPECT_FALSE(cut.step_bound_met);
  EXPECT_GT(cut.largest_step_mm, options.max_step_mm);
  EXPECT_FALSE(cut.collision_free);
  EXPECT_NE(cut.describe(d.mechanism).find("not ruled out"), std::string::npos);
  options.require_step_bound = false;
  EXPECT_TRUE(find_collisions(d.mechanism, options).collision_free);
  const CollisionReport full = find_collisions(d.mechanism);
  EXPECT_TRUE(full.step_bound_met);
  EXPECT_LE(full.largest_step_mm, 0.1);
}

// Refined outlines can hold runs of collinear vertices, whose ear-clipped
// triangles have no area: they must not report crossings. (Patches 1 and 3
// are the rockers of a PM, on parallel planes that never meet.)
TEST(Collision, ZeroAreaTrianglesOfCollinearVerticesCrossNothing) {
  const Design d = read_design(testing::fixture_path("collinear_outline"));
  ASSERT_EQ(d.outlines.size(), 2u);
  EXPECT_TRUE(find_collisions(d.mechanism).collision_free);
}

}  // namespace
}  // namespace popup
