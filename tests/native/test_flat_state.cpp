// The flat states: stacking from the nearby poses and visibility from above.
// pm_root without its pull-tab: h1 at y = -40, h2 at -10, h3 at 40, h4 at 10,
// every hinge over x in [-50, 50]. At t = 0: T1 = [-40, 10] (ground),
// T2 = [-40, -10] on it, T4 = [10, 40] and the coupler T3 = [-10, 40] on top.
// At t = 1: T2 = [-70, -40] and T4 = [-20, 10] flipped, T3 = [-70, -20].
#include <gtest/gtest.h>

#include <algorithm>

#include "popup/flat_state.h"
#include "support.h"

namespace popup {
namespace {

using testing::patch_of;

Mechanism bare_pm_root() {
  LinkageTree tree = testing::example("pm_root").tree;
  tree.pull_tab.enabled = false;
  return build_mechanism(tree);
}

TEST(FlatState, StackingFollowsTheNearbyPoses) {
  const Mechanism m = bare_pm_root();
  const int t1 = patch_of(m, 0, 1).id, t2 = patch_of(m, 0, 2).id, t3 = patch_of(m, 0, 3).id, t4 = patch_of(m, 0, 4).id;
  const FlatLayout start = flat_layout(m, FlatState::Untransformed);
  EXPECT_EQ(start.layers_at({0, -25}), (std::vector<int>{t2, t1}));
  EXPECT_EQ(start.layers_at({0, 0}), (std::vector<int>{t3, t1}));
  EXPECT_EQ(start.layers_at({0, 25}), (std::vector<int>{t3, t4}));
  const FlatLayout end = flat_layout(m, FlatState::Transformed);
  EXPECT_EQ(end.layers_at({0, -55}), (std::vector<int>{t3, t2}));
  EXPECT_EQ(end.layers_at({0, -30}), (std::vector<int>{t3, t1}));
  EXPECT_EQ(end.layers_at({0, -5}), (std::vector<int>{t4, t1}));
  for (int face : start.face) EXPECT_EQ(face, 1);
  EXPECT_EQ(end.face[t1], 1);
  EXPECT_EQ(end.face[t2], -1);
  EXPECT_EQ(end.face[t3], 1);
  EXPECT_EQ(end.face[t4], -1);
}

TEST(FlatState, VisibleAreasFromAbove) {
  const Mechanism m = bare_pm_root();
  const int n = static_cast<int>(m.patches.size());
  const int t1 = patch_of(m, 0, 1).id, t2 = patch_of(m, 0, 2).id, t3 = patch_of(m, 0, 3).id, t4 = patch_of(m, 0, 4).id;
  const double px = 0.5, cell = px * px;
  const VisibilityRaster start = visibility(flat_layout(m, FlatState::Untransformed), px);
  std::vector<double> a = start.visible_area(n);
  EXPECT_NEAR(a[t2], 30.0 * 100.0, 400 * cell);
  EXPECT_NEAR(a[t3], 50.0 * 100.0, 400 * cell);
  EXPECT_NEAR(a[t1], 0.0, 400 * cell);
  EXPECT_NEAR(a[t4], 0.0, 400 * cell);
  const VisibilityRaster end = visibility(flat_layout(m, FlatState::Transformed), px);
  a = end.visible_area(n);
  EXPECT_NEAR(a[t3], 50.0 * 100.0, 400 * cell);
  EXPECT_NEAR(a[t4], 30.0 * 100.0, 400 * cell);
  EXPECT_NEAR(a[t1] + a[t2], 0.0, 400 * cell);
  // The rocker shows its back; the coupler its front.
  for (size_t k = 0; k < end.patch.size(); ++k) {
    if (end.patch[k] == t4) {
      EXPECT_EQ(end.face[k], -1);
    }
    if (end.patch[k] == t3) {
      EXPECT_EQ(end.face[k], 1);
    }
  }
}

TEST(FlatState, RasterCoversExactlyTheUnionOfPatches) {
  const Mechanism m = bare_pm_root();
  // Both states cover an 80 x 100 mm rectangle.
  for (FlatState s : {FlatState::Untransformed, FlatState::Transformed}) {
    const VisibilityRaster r = visibility(flat_layout(m, s), 1.0, Eigen::Vector4d(-100, -100, 100, 100));
    int covered = 0;
    for (int p : r.patch) covered += p >= 0;
    EXPECT_NEAR(covered, 8000, 250);
  }
}

TEST(FlatState, GluedPiecesLieOnTheFaceTheyAreGluedTo) {
  // Inside the root's first fold, the child's T1 lies on the ground and its
  // T2 under the root's T2.
  const Design d = testing::example("pm_on_pm_inner");
  const Mechanism& m = d.mechanism;
  const FlatLayout start = flat_layout(m, FlatState::Untransformed);
  const std::vector<int> layers = start.layers_at({0, -35});
  const int root_t1 = patch_of(m, 0, 1).id, root_t2 = patch_of(m, 0, 2).id;
  const int child_t1 = patch_of(m, 1, 1).id, child_t2 = patch_of(m, 1, 2).id;
  ASSERT_GE(layers.size(), 4u);
  EXPECT_EQ(layers.front(), root_t2);
  EXPECT_EQ(layers[1], child_t2);
  EXPECT_EQ(layers[layers.size() - 2], child_t1);
  EXPECT_EQ(layers.back(), root_t1);
}

TEST(FlatState, PiecesGluedOnGluedPiecesStayBetweenTheirLayers) {
  // An EP glued behind the inner child's T1, which lies on the ground: it
  // must stay above the ground, under the child's T1.
  LinkageTree tree = testing::example("pm_on_pm_inner").tree;
  LinkageNode ep;
  ep.id = 2;
  ep.type = NodeType::EP;
  ep.parent = 1;
  ep.linkage = LinkageKind::Extended;
  ep.host_patch = 1;
  // The child's T1 spans y in [-40, -20], x in [-30, 30]: the EP reaches past its end.
  ep.parameters = {20, -38, 45, -38, 45, -22, 20, -22};
  tree.nodes.push_back(ep);
  const Mechanism m = build_mechanism(tree);
  const FlatLayout start = flat_layout(m, FlatState::Untransformed);
  const int ground = patch_of(m, 0, 1).id, root_t2 = patch_of(m, 0, 2).id;
  const int child_t1 = patch_of(m, 1, 1).id, extended = patch_of(m, 2, 0).id;
  EXPECT_EQ(start.layers_at({40, -30}), (std::vector<int>{root_t2, extended, ground}));
  const std::vector<int> layers = start.layers_at({25, -30});
  const auto at = [&](int p) { return std::find(layers.begin(), layers.end(), p) - layers.begin(); };
  EXPECT_LT(at(child_t1), at(extended));
  EXPECT_LT(at(extended), at(ground));
}

}  // namespace
}  // namespace popup
