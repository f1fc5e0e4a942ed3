// Outlines replacing the tree's (refinement, hand edits): what is accepted,
// what is refused and with which message, and how the design file keeps them.
#include "popup/patch_outline.h"

#include "popup/collision.h"
#include "support.h"

namespace popup::testing {
namespace {

// The patch's outline with a notch pushed `depth` mm into the middle of its
// edge k (an edge that carries no hinge).
Polygon2 notched(const Polygon2& polygon, size_t k, double depth) {
  const Vec2 a = polygon[k], b = polygon[(k + 1) % polygon.size()];
  const Vec2 inward = Vec2(-(b - a).y(), (b - a).x()).normalized();  // left of a counter-clockwise edge
  Polygon2 out(polygon.begin(), polygon.begin() + static_cast<long>(k) + 1);
  out.push_back(a + 0.4 * (b - a));
  out.push_back(a + 0.5 * (b - a) + depth * inward);
  out.push_back(a + 0.6 * (b - a));
  out.insert(out.end(), polygon.begin() + static_cast<long>(k) + 1, polygon.end());
  return out;
}

// An edge of the patch that no hinge runs along.
size_t free_edge(const Mechanism& m, int patch) {
  const Polygon2& poly = m.patches[static_cast<size_t>(patch)].polygon;
  for (size_t k = 0; k < poly.size(); ++k) {
    const Vec2 mid = 0.5 * (poly[k] + poly[(k + 1) % poly.size()]);
    bool on_hinge = false;
    for (const Hinge& h : m.hinges)
      if ((h.patches[0] == patch || h.patches[1] == patch) && distance_to_segment(mid, h.line[0], h.line[1]) < 1e-6)
        on_hinge = true;
    if (!on_hinge) return k;
  }
  ADD_FAILURE() << "patch " << patch << " has a hinge on every edge";
  return 0;
}

TEST(PatchOutline, EveryExampleAcceptsItsOwnOutlines) {
  for (const std::string& name : example_names()) {
    Design d = example(name);
    Outlines same;
    for (const Patch& p : d.mechanism.patches) same[p.id] = p.polygon;
    EXPECT_NO_THROW(apply_outlines(d.mechanism, same)) << name;
  }
}

TEST(PatchOutline, ANotchOffTheHingesIsKeptAndCollisionsStillChecked) {
  Design d = example("pm_root");
  const int patch = 2;  // T3, the coupler: hinges h2 and h3 on two opposite edges
  const Polygon2 outline = notched(d.mechanism.patches[patch].polygon, free_edge(d.mechanism, patch), 2.0);
  d.outlines[patch] = outline;
  apply_outlines(d.mechanism, d.outlines);
  EXPECT_EQ(d.mechanism.patches[patch].polygon.size(), outline.size());
  EXPECT_TRUE(find_collisions(d.mechanism).collision_free);

  const std::string path = temp_path("notched.json");
  write_design(d, path);
  const Design back = read_design(path);
  ASSERT_EQ(back.outlines.size(), 1u);
  ASSERT_EQ(back.mechanism.patches[patch].polygon.size(), outline.size());
  for (size_t k = 0; k < outline.size(); ++k)
    EXPECT_LT((back.mechanism.patches[patch].polygon[k] - outline[k]).norm(), 1e-9);
}

TEST(PatchOutline, MovingAHingeCornerIsABrokenHinge) {
  Design d = example("pm_root");
  Polygon2 outline = d.mechanism.patches[2].polygon;
  outline[0] += Vec2(1.5, 0.7);
  const std::string message = error_message([&] { apply_outlines(d.mechanism, {{2, outline}}); });
  EXPECT_NE(message.find("patch 2 (T3 of node 0)"), std::string::npos) << message;
  EXPECT_NE(message.find("broken hinge"), std::string::npos) << message;

  // Read from a file, the message says where.
  nlohmann::json j = to_json(example("pm_root"));
  nlohmann::json vertices = nlohmann::json::array();
  for (const Vec2& v : outline) vertices.push_back({v.x(), v.y()});
  j["outlines"] = {{{"patch", 2}, {"polygon", vertices}}};
  const std::string from_file = error_message([&] { design_from_json(j, "edited.json"); });
  EXPECT_EQ(from_file.rfind("edited.json: outlines: patch 2", 0), 0u) << from_file;
}

TEST(PatchOutline, RefusesClockwiseCrossingAndUnknownPatches) {
  Design d = example("pm_root");
  Polygon2 reversed(d.mechanism.patches[2].polygon.rbegin(), d.mechanism.patches[2].polygon.rend());
  EXPECT_NE(error_message([&] { apply_outlines(d.mechanism, {{2, reversed}}); }).find("counter-clockwise"),
            std::string::npos);
  Polygon2 bow = d.mechanism.patches[2].polygon;
  std::swap(bow[0], bow[1]);
  EXPECT_NE(error_message([&] { apply_outlines(d.mechanism, {{2, bow}}); }).find("crosses itself"), std::string::npos);
  EXPECT_NE(error_message([&] { apply_outlines(d.mechanism, {{99, bow}}); }).find("no such patch"), std::string::npos);
}

}  // namespace
}  // namespace popup::testing
