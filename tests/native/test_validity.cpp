// Validity of a parameter vector before any simulation: each rule refuses a
// design that breaks it, with a message naming the node and the rule.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>

#include "popup/collision.h"
#include "popup/error.h"
#include "popup/mechanism.h"
#include "support.h"

namespace popup {
namespace {

// Builds `name` after `edit`, expecting a refusal that mentions `fragment`.
void expect_invalid(const std::string& name, const std::function<void(LinkageTree&)>& edit,
                    const std::string& fragment) {
  LinkageTree tree = testing::example(name).tree;
  edit(tree);
  const std::string message = testing::error_message([&] { build_mechanism(tree); });
  EXPECT_NE(message.find(fragment), std::string::npos) << name << ": wanted " << fragment << "\ngot: " << message;
}

TEST(Validity, ExamplesAreValid) {
  for (const std::string& name : testing::example_names()) EXPECT_NO_THROW(build_mechanism(testing::example(name).tree)) << name;
}

TEST(Validity, DegeneratePatches) {
  expect_invalid("pm_root", [](LinkageTree& t) { t.nodes[0].parameters[2] = 0.0; }, "0 < d2 < d3");
  expect_invalid("pm_root", [](LinkageTree& t) { t.nodes[0].parameters[3] = t.nodes[0].parameters[2]; }, "0 < d2 < d3");
  expect_invalid("pm_root", [](LinkageTree& t) { std::swap(t.nodes[0].parameters[4], t.nodes[0].parameters[5]); },
                 "hinge h1 must end");
  expect_invalid("vm_root", [](LinkageTree& t) { t.nodes[0].parameters[5] = -1.0; }, "radius >= 0");
  expect_invalid("vm_root", [](LinkageTree& t) { t.nodes[0].parameters[7] = 99.8; }, "hinge h2 must end");
  // A bow-tie extended patch.
  expect_invalid("ep_on_pm",
                 [](LinkageTree& t) {
                   auto& p = t.nodes[1].parameters;
                   std::swap(p[0], p[2]);
                   std::swap(p[1], p[3]);
                 },
                 "degenerate or self-intersecting");
}

TEST(Validity, VFoldAngleRules) {
  // beta and alpha turning opposite ways would break angle(h1,h2) = angle(h3,h4).
  expect_invalid("vm_root", [](LinkageTree& t) { t.nodes[0].parameters[4] = -50.0; }, "of one sign");
  expect_invalid("vm_root", [](LinkageTree& t) { t.nodes[0].parameters[4] = 160.0; }, "under 179");
  expect_invalid("vm_on_pm_inner", [](LinkageTree& t) { t.nodes[1].parameters[1] = -15.0; }, "positive beta and alpha");
}

TEST(Validity, HingeLinkageRules) {
  expect_invalid("pm_on_pm_inner", [](LinkageTree& t) { t.nodes[1].parent_hinge = 2; t.nodes[1].host_patch = 2; },
                 "starts folded");
  expect_invalid("pm_on_pm_opposite", [](LinkageTree& t) { t.nodes[1].parent_hinge = 1; t.nodes[1].host_patch = 1; },
                 "starts straight");
  expect_invalid("pm_on_pm_inner", [](LinkageTree& t) { t.nodes[1].host_patch = 3; }, "is not at the parent's hinge");
  // The child's h1 slid off the end of the parent's hinge: nothing to glue it to.
  expect_invalid("pm_on_pm_inner",
                 [](LinkageTree& t) {
                   for (size_t k = 2; k < 10; ++k) t.nodes[1].parameters[k] += 100.0;
                 },
                 "to be glued there");
}

TEST(Validity, ExtendedPatchRules) {
  // The EP on T2 pushed across its hinge h1 (the line y = -40): as T2 turns
  // about h1, that paper would pass through the ground.
  expect_invalid("ep_on_pm",
                 [](LinkageTree& t) {
                   auto& p = t.nodes[2].parameters;
                   for (size_t k = 1; k < p.size(); k += 2) p[k] -= 25.0;
                 },
                 "crosses a hinge line");
  // Moved sideways off its host: not glued to anything.
  expect_invalid("ep_on_pm",
                 [](LinkageTree& t) {
                   auto& p = t.nodes[1].parameters;
                   for (size_t k = 0; k < p.size(); k += 2) p[k] += 60.0;
                 },
                 "overlaps its host");
}

// Paper glued onto the ground lies on the page: it may reach past the
// ground's hinge h1 (the line y = -40), where T2 comes to rest on it at the
// end; the motion stays free of collisions with the page as an obstacle.
TEST(Validity, PaperOnThePageMayReachPastTheGroundsHinges) {
  LinkageTree tree = testing::example("ep_on_pm").tree;
  auto& p = tree.nodes[1].parameters;  // on the ground, y from -30 to 0
  for (size_t k = 1; k < p.size(); k += 2) p[k] -= 25.0;
  const Mechanism m = build_mechanism(tree);
  const Patch& on_page = testing::patch_of(m, 1, 0);
  double lowest = 1e300;
  for (const Vec2& v : on_page.polygon) lowest = std::min(lowest, v.y());
  EXPECT_LT(lowest, -50.0);
  CollisionOptions options;
  options.ground_collision = true;
  options.max_step_mm = 0.5;
  const CollisionReport report = find_collisions(m, options);
  EXPECT_TRUE(report.collision_free) << report.describe(m);
}

TEST(Validity, SlideMechanismRules) {
  // Too short to reach through its slit all the way (the slit moves up to 40 mm away).
  expect_invalid("sm_on_pm", [](LinkageTree& t) { t.nodes[1].parameters[4] = 30.0; }, "does not stay through its slit");
  // Slit line beyond the coupler's far hinge.
  expect_invalid("sm_on_pm", [](LinkageTree& t) { t.nodes[1].parameters[1] = 95.0; t.nodes[1].parameters[4] = 120.0; },
                 "does not fit on T3");
  // Hinge off the ground patch.
  expect_invalid("sm_on_pm", [](LinkageTree& t) { t.nodes[1].parameters[0] = 55.0; }, "does not lie on its host");
  expect_invalid("sm_on_pm", [](LinkageTree& t) { t.nodes[1].parameters[1] = t.nodes[1].parameters[0]; },
                 "lies on its hinge line");
  expect_invalid("sm_on_vm", [](LinkageTree& t) { t.nodes[1].parameters[1] = t.nodes[1].parameters[0]; },
                 "within 1..89 degrees");
  expect_invalid("sm_on_vm", [](LinkageTree& t) { t.nodes[1].parameters[4] = 25.0; }, "does not stay through its slit");
}

TEST(Validity, ThePullTabIsAsWideAsAKnifeCuts) {
  // vm_root's T4 is a wedge; starting h3 3 mm from the apex leaves a corner
  // 1.3 mm from h4 there, far from where the tab joins T4 (halfway along h4).
  LinkageTree tree = testing::example("vm_root").tree;
  tree.nodes[0].parameters[9] = 3.0;
  const Mechanism m = build_mechanism(tree);
  const auto tab = std::find_if(m.patches.begin(), m.patches.end(), [](const Patch& p) { return p.role == PatchRole::Tab; });
  ASSERT_NE(tab, m.patches.end());
  double longest = 0.0;
  for (size_t i = 0; i < tab->polygon.size(); ++i)
    longest = std::max(longest, (tab->polygon[(i + 1) % tab->polygon.size()] - tab->polygon[i]).norm());
  const double width = std::abs(signed_area(tab->polygon)) / longest;  // a rectangle's
  EXPECT_GE(width, CraftLimits{}.min_strip_mm);
  EXPECT_NEAR(width, PullTabOptions{}.throw_mm, 1e-6);
  // pm_root's T4 6 mm wide leaves room for a tab of 2.7 mm only: refused.
  expect_invalid("pm_root", [](LinkageTree& t) { t.nodes[0].parameters[2] = 6.0; }, "narrower than a knife cuts");
}

TEST(Validity, SlitIsAsLongAsTheSlidePatchNeeds) {
  for (const char* name : {"sm_on_pm", "sm_on_vm", "figure9"}) {
    const Mechanism m = build_mechanism(testing::example(name).tree);
    ASSERT_FALSE(m.slits.empty()) << name;
    for (const Slit& slit : m.slits) {
      const Patch& slide = m.patches[slit.slide_patch];
      const double width = (slide.polygon[1] - slide.polygon[0]).norm();
      const double length = (slit.line[1] - slit.line[0]).norm();
      EXPECT_GE(length, width) << name;
    }
  }
}

}  // namespace
}  // namespace popup
