// Texture painting: the face rules of section 4.4, and each flat state's top
// view, composed from the faces that show, reproducing its picture.
// pm_root without its tab (see test_flat_state.cpp): T2 shows its front at
// t = 0 and flips; T4 shows its back at t = 1; the coupler T3 shows its front
// in both states (a conflict: painted from the source); T1 is hidden in both.
#include <gtest/gtest.h>

#include <cmath>

#include "popup/flat_state.h"
#include "popup/motion.h"
#include "popup/painting.h"
#include "support.h"

namespace popup {
namespace {

using testing::patch_of;

cv::Vec3b source_colour(double x, double y) {
  return cv::Vec3b(static_cast<unsigned char>(128 + x), static_cast<unsigned char>(128 + y), 40);
}
cv::Vec3b target_colour(double x, double y) {
  return cv::Vec3b(30, static_cast<unsigned char>(128 - x), static_cast<unsigned char>(180 + y));
}

struct Scene {
  Mechanism mechanism;
  Pattern source, target;
  std::vector<FaceTexture> faces;
  // The source leaves out the coupler's far end (y > 20): a redundant region.
  explicit Scene(double source_top = 40.0, RedundantPaint redundant = RedundantPaint::Average) {
    LinkageTree tree = testing::example("pm_root").tree;
    tree.pull_tab.enabled = false;
    mechanism = build_mechanism(tree);
    source = load_pattern(testing::write_picture(
        "paint_source_" + std::to_string(static_cast<int>(source_top)),
        [=](double x, double y) { return std::abs(x) <= 50 && y >= -40 && y <= source_top; }, source_colour));
    target = load_pattern(testing::write_picture(
        "paint_target", [](double x, double y) { return std::abs(x) <= 50 && y >= -70 && y <= 10; }, target_colour));
    PageOptions page;
    page.margin_mm = 5.0;
    place_on_page(source, target, page);
    PaintOptions options;
    options.dpi = 50.8;  // 0.5 mm per pixel keeps the test quick
    options.redundant = redundant;
    faces = paint_faces(mechanism, source, target, options);
  }
  const FaceTexture& face(int node, int index, int side) const {
    const int id = patch_of(mechanism, node, index).id;
    for (const FaceTexture& f : faces)
      if (f.patch == id && f.face == side) return f;
    throw Error("no such face");
  }
};

double error(const Eigen::Vector4d& a, const Eigen::Vector4d& b) { return (a - b).head<3>().cwiseAbs().maxCoeff(); }

TEST(Painting, EveryFaceOfEveryPatchGetsItsOwnTexture) {
  const Scene s;
  ASSERT_EQ(s.faces.size(), 2 * s.mechanism.patches.size());
  for (const FaceTexture& f : s.faces) {
    EXPECT_FALSE(f.image.empty());
    EXPECT_EQ(f.image.type(), CV_8UC4);
    const Patch& patch = s.mechanism.patches[f.patch];
    // The texture covers the patch: its vertices map into [0, 1].
    for (const Vec2& v : patch.polygon) {
      const Vec2 uv = f.uv(v);
      EXPECT_GE(uv.x(), -1e-9);
      EXPECT_LE(uv.x(), 1.0 + 1e-9);
      EXPECT_GE(uv.y(), -1e-9);
      EXPECT_LE(uv.y(), 1.0 + 1e-9);
    }
  }
  EXPECT_TRUE(s.face(0, 3, 1).seen_untransformed && s.face(0, 3, 1).seen_transformed);
  EXPECT_TRUE(s.face(0, 2, 1).seen_untransformed && !s.face(0, 2, 1).seen_transformed);
  EXPECT_TRUE(!s.face(0, 4, -1).seen_untransformed && s.face(0, 4, -1).seen_transformed);
  EXPECT_TRUE(!s.face(0, 1, 1).seen_untransformed && !s.face(0, 1, 1).seen_transformed);
}

TEST(Painting, TopViewsReproduceThePictures) {
  const Scene s;
  const Mechanism& m = s.mechanism;
  const FlatLayout start = flat_layout(m, FlatState::Untransformed);
  const FlatLayout end = flat_layout(m, FlatState::Transformed);
  const std::vector<Pose> poses = patch_poses(m, 1.0);
  const int coupler = patch_of(m, 0, 3).id;
  // Colours are within one or two levels of the pictures wherever the rules
  // allow it: everywhere at t = 0; at t = 1 wherever the face shown is not
  // the coupler's front, which shows the source in both states.
  double worst_start = 0.0, worst_end = 0.0, sum_end = 0.0;
  int n_end = 0;
  for (double y = -39.0; y <= 39.0; y += 2.0)
    for (double x = -49.0; x <= 49.0; x += 2.0) {
      const Vec2 p(x, y);
      const int top = start.layers_at(p).front();
      const Eigen::Vector4d painted = s.faces[2 * top].colour_at(p);  // front faces come first
      worst_start = std::max(worst_start, error(painted, s.source.colour_at(p)));
    }
  for (double y = -69.0; y <= 9.0; y += 2.0)
    for (double x = -49.0; x <= 49.0; x += 2.0) {
      const Vec2 q(x, y);
      const int top = end.layers_at(q).front();
      const Vec3 material = poses[top].inverse() * lift(q);
      const FaceTexture& shown = s.faces[2 * top + (end.face[top] > 0 ? 0 : 1)];
      const Eigen::Vector4d painted = shown.colour_at(Vec2(material.x(), material.y()));
      if (top == coupler) {
        EXPECT_LT(error(painted, s.source.colour_at(Vec2(material.x(), material.y()))), 3.0 / 255) << x << " " << y;
        continue;
      }
      worst_end = std::max(worst_end, error(painted, s.target.colour_at(q)));
      sum_end += error(painted, s.target.colour_at(q));
      ++n_end;
    }
  EXPECT_LT(worst_start, 3.0 / 255);
  ASSERT_GT(n_end, 100);
  EXPECT_LT(worst_end, 3.0 / 255);
  EXPECT_LT(sum_end / n_end, 1.0 / 255);
}

TEST(Painting, RedundantRegionsTakeTheAverageColour) {
  const Scene s(20.0);
  const FaceTexture& coupler = s.face(0, 3, 1);
  // Inside the source's shape: the source; past its top (y > 20): neither picture.
  EXPECT_LT(error(coupler.colour_at({0, 10}), s.source.colour_at({0, 10})), 3.0 / 255);
  const Eigen::Vector4d far_end = coupler.colour_at({0, 30});
  EXPECT_GT(error(far_end, s.source.colour_at({0, 19})), 10.0 / 255);
  EXPECT_NEAR(far_end[3], 1.0, 1e-9);
  // The average of the two pictures' colours is a fixed colour: the same
  // across the whole redundant strip.
  EXPECT_LT(error(far_end, coupler.colour_at({-40, 35})), 1.0 / 255);
}

TEST(Painting, RedundantRegionsCanTakeThePagesColour) {
  const Scene average(20.0), page(20.0, RedundantPaint::Page);
  const Eigen::Vector4d far_end = page.face(0, 3, 1).colour_at({0, 30});
  EXPECT_LT(error(far_end, page_colour()), 1.0 / 255);
  EXPECT_GT(error(average.face(0, 3, 1).colour_at({0, 30}), page_colour()), 10.0 / 255);
  // The pictures are painted as before.
  EXPECT_LT(error(page.face(0, 3, 1).colour_at({0, 10}), page.source.colour_at({0, 10})), 3.0 / 255);
  EXPECT_EQ(redundant_paint_from_string(to_string(RedundantPaint::Page)), RedundantPaint::Page);
  EXPECT_NE(testing::error_message([] { redundant_paint_from_string("grey"); }).find("average or page"), std::string::npos);
}

TEST(Painting, ThePageShowsWhatNoPatchCovers) {
  // Pictures a little larger than the pop-up in each state: the source
  // reaches x = 60 (the pop-up stops at 50), the target y = -80 (it stops at -70).
  const Mechanism m = Scene().mechanism;
  Pattern source = load_pattern(testing::write_picture(
      "page_source", [](double x, double y) { return std::abs(x) <= 60 && std::abs(y) <= 40; }, source_colour));
  Pattern target = load_pattern(testing::write_picture(
      "page_target", [](double x, double y) { return std::abs(x) <= 50 && y >= -80 && y <= 10; }, target_colour));
  PageOptions layout;
  layout.margin_mm = 5.0;
  place_on_page(source, target, layout);
  PaintOptions options;
  options.dpi = 50.8;
  const FaceTexture page = paint_page(m, source, target, 210.0, 210.0, options);
  EXPECT_EQ(page.patch, -1);
  EXPECT_TRUE(page.seen_untransformed && page.seen_transformed);
  EXPECT_LT(error(page.colour_at({55, 0}), source.colour_at({55, 0})), 3.0 / 255);
  EXPECT_NEAR(page.colour_at({55, 0})[3], 1.0, 1e-9);
  EXPECT_LT(error(page.colour_at({0, -75}), target.colour_at({0, -75})), 3.0 / 255);
  EXPECT_NEAR(page.colour_at({0, 0})[3], 0.0, 1e-9);      // under the pop-up in both states
  EXPECT_NEAR(page.colour_at({-90, 90})[3], 0.0, 1e-9);   // outside both pictures
  EXPECT_THROW(paint_page(m, source, target, 0.0, 210.0, options), Error);
}

TEST(Painting, RefusesUnreachableResolutions) {
  const Scene s;
  PaintOptions bad;
  bad.dpi = 0;
  EXPECT_THROW(paint_faces(s.mechanism, s.source, s.target, bad), Error);
  bad.dpi = 5000;
  EXPECT_THROW(paint_faces(s.mechanism, s.source, s.target, bad), Error);
}

}  // namespace
}  // namespace popup
