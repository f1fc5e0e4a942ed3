// The one design check (design_check.h): what `popup-book check`, the binding
// and refinement all run. It passes the shipped examples and names what fails:
// a joint too few, a crossing, the page when the design makes it an obstacle.
#include <gtest/gtest.h>

#include <set>

#include "popup/design_check.h"
#include "support.h"

namespace popup {
namespace {

bool mentions(const std::vector<std::string>& failures, const std::string& text) {
  for (const std::string& f : failures)
    if (f.find(text) != std::string::npos) return true;
  return false;
}

TEST(DesignCheck, PassesTheExamples) {
  for (const char* name : {"pm_root", "vm_on_pm_opposite", "sm_on_vm", "figure9"}) {
    const DesignCheck check = check_design(testing::example(name));
    EXPECT_TRUE(check.ok()) << name << ": " << (check.failures.empty() ? "" : check.failures.front());
    EXPECT_EQ(check.degrees_of_freedom.value(), 1) << name;
  }
}

TEST(DesignCheck, AMissingJointLeavesTheMechanismFreeToFlop) {
  Design d = testing::example("pm_root");
  // Drop h3 (T3 to T4): the coupler and the follower move on their own.
  const auto h3 = std::find_if(d.mechanism.hinges.begin(), d.mechanism.hinges.end(),
                               [](const Hinge& h) { return h.node == 0 && h.index == 3; });
  ASSERT_NE(h3, d.mechanism.hinges.end());
  d.mechanism.hinges.erase(h3);
  const DesignCheck check = check_design(d);
  EXPECT_EQ(check.degrees_of_freedom.value(), 3);
  ASSERT_FALSE(check.ok());
  EXPECT_FALSE(check.kinematics_ok());
  EXPECT_NE(check.failures.front().find("3 degrees of freedom, not 1"), std::string::npos) << check.failures.front();
}

TEST(DesignCheck, NamesTheCrossingPatches) {
  const Design d = read_design(testing::fixture_path("coupler_crossing"));
  const DesignCheck check = check_design(d);
  EXPECT_TRUE(check.kinematics_ok());
  ASSERT_FALSE(check.ok());
  const std::string root_t4 = describe_patch(testing::patch_of(d.mechanism, 0, 4));
  const std::string child_t3 = describe_patch(testing::patch_of(d.mechanism, 1, 3));
  EXPECT_TRUE(mentions(check.failures, root_t4 + " passes through " + child_t3)) << check.failures.front();
}

TEST(DesignCheck, ThePageIsAnObstacleAsTheDesignSaysUnlessTold) {
  const Design d = read_design(testing::fixture_path("under_page"));
  ASSERT_TRUE(d.options.ground_collision);
  const DesignCheck as_made = check_design(d);
  EXPECT_TRUE(as_made.ground_collision);
  EXPECT_TRUE(mentions(as_made.failures, "passes through the page"));
  DesignCheckOptions free_standing;
  free_standing.ground_collision = false;
  const DesignCheck lifted = check_design(d, free_standing);
  EXPECT_FALSE(lifted.ground_collision);
  EXPECT_TRUE(lifted.ok()) << lifted.failures.front();
}

TEST(PatchName, EveryPatchOfADesignHasItsOwnName) {
  for (const std::string& name : testing::example_names()) {
    const Design d = testing::example(name);
    std::set<std::string> names;
    for (const Patch& p : d.mechanism.patches) {
      names.insert(patch_name(p));
      EXPECT_EQ(describe_patch(p), "patch " + std::to_string(p.id) + " (" + patch_name(p) + ")");
    }
    EXPECT_EQ(names.size(), d.mechanism.patches.size()) << name;
  }
}

}  // namespace
}  // namespace popup
