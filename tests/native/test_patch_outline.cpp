// Outlines replacing the tree's (refinement, hand edits): what is accepted,
// what is refused and with which message, and how the design file keeps them.
#include "popup/patch_outline.h"

#include "popup/collision.h"
#include "popup/design_check.h"
#include "popup/motion.h"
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

// The k of the polygon's edge k -> k + 1 that runs along hinge `h` and does
// not end at the polygon's last vertex; the polygon's size when none does.
size_t edge_along(const Polygon2& polygon, const Hinge& h) {
  for (size_t k = 0; k + 1 < polygon.size(); ++k)
    if (distance_to_segment(polygon[k], h.line[0], h.line[1]) < 1e-9 &&
        distance_to_segment(polygon[k + 1], h.line[0], h.line[1]) < 1e-9)
      return k;
  return polygon.size();
}

// The patch's outline with its edge along hinge `h` cut back to the stretch
// between fractions s0 and s1 of that edge: elsewhere the edge is moved 2 mm
// into the patch, off the hinge's line.
Polygon2 hinge_cut_back(const Polygon2& polygon, const Hinge& h, double s0, double s1) {
  const size_t k = edge_along(polygon, h);
  if (k == polygon.size()) {
    ADD_FAILURE() << "no edge of the polygon runs along hinge " << h.id;
    return polygon;
  }
  const Vec2 a = polygon[k], b = polygon[k + 1];
  const Vec2 inward = Vec2(-(b - a).y(), (b - a).x()).normalized() * 2.0;
  Polygon2 out(polygon.begin(), polygon.begin() + static_cast<long>(k));
  const Vec2 q0 = a + s0 * (b - a), q1 = a + s1 * (b - a);
  if (s0 > 0) out.insert(out.end(), {a + inward, q0 + inward});
  out.insert(out.end(), {q0, q1});
  if (s1 < 1) out.insert(out.end(), {q1 + inward, b + inward});
  else out.push_back(b);
  out.insert(out.end(), polygon.begin() + static_cast<long>(k) + 2, polygon.end());
  return out;
}

// The hinge of patch 2 (pm_root's coupler) that edge_along finds.
const Hinge& coupler_hinge(const Mechanism& m) {
  for (const Hinge& h : m.hinges)
    if ((h.patches[0] == 2 || h.patches[1] == 2) && edge_along(m.patches[2].polygon, h) < m.patches[2].polygon.size())
      return h;
  ADD_FAILURE() << "the coupler has no such hinge";
  return m.hinges.front();
}

TEST(PatchOutline, AHingeIsShortenedToWhereBothPatchesStillMeet) {
  Design d = example("pm_root");
  const Hinge h = coupler_hinge(d.mechanism);
  const double length = (h.line[1] - h.line[0]).norm();
  ASSERT_GT(length, 30.0);
  const Polygon2 edge_owner = d.mechanism.patches[2].polygon;
  d.outlines[2] = hinge_cut_back(edge_owner, h, 0.3, 1.0);
  apply_outlines(d.mechanism, d.outlines);
  const Hinge& kept = d.mechanism.hinges[static_cast<size_t>(h.id)];
  EXPECT_NEAR((kept.line[1] - kept.line[0]).norm(), 0.7 * length, 1e-9);
  // On the same line, so the axis is the same; both ends on both patches' edges.
  for (const Vec2& end : kept.line) {
    EXPECT_LT(distance_to_segment(end, h.line[0], h.line[1]), 1e-9);
    for (int p : kept.patches) EXPECT_LT(distance_to_boundary(d.mechanism.patches[static_cast<size_t>(p)].polygon, end), 1e-9);
  }
  // The design still works, and its file keeps the shorter hinge.
  simulate(d);
  EXPECT_TRUE(check_design(d).ok()) << check_design(d).failures.front();
  const std::string path = temp_path("short_hinge.json");
  write_design(d, path);
  const Design back = read_design(path);
  for (int k = 0; k < 2; ++k) EXPECT_LT((back.mechanism.hinges[static_cast<size_t>(h.id)].line[k] - kept.line[k]).norm(), 1e-9);
}

TEST(PatchOutline, AHingeShorterThanAWorkingHingeOrInTwoPartsIsBroken) {
  Design d = example("pm_root");
  const Hinge h = coupler_hinge(d.mechanism);
  const Mechanism before = d.mechanism;
  const double length = (h.line[1] - h.line[0]).norm();
  const double keep = 5.0 / length;  // 5 mm: a working hinge needs 8
  const std::string message =
      error_message([&] { apply_outlines(d.mechanism, {{2, hinge_cut_back(before.patches[2].polygon, h, 0.5, 0.5 + keep)}}); });
  EXPECT_NE(message.find("patch 2 (T3 of node 0): broken hinge " + std::to_string(h.id)), std::string::npos) << message;
  EXPECT_NE(message.find("keep 5.0 mm of it, and a working hinge needs 8.0 mm"), std::string::npos) << message;
  // A refused outline leaves the mechanism as it was.
  EXPECT_EQ(d.mechanism.patches[2].polygon.size(), before.patches[2].polygon.size());
  EXPECT_LT((d.mechanism.hinges[static_cast<size_t>(h.id)].line[0] - h.line[0]).norm(), 1e-12);

  // A notch into the middle of the hinge's edge leaves it in two parts.
  const Polygon2& poly = before.patches[2].polygon;
  const size_t edge = edge_along(poly, h);
  const std::string split = error_message([&] { apply_outlines(d.mechanism, {{2, notched(poly, edge, 2.0)}}); });
  EXPECT_NE(split.find("broken hinge " + std::to_string(h.id)), std::string::npos) << split;
  EXPECT_NE(split.find("2 separate stretches"), std::string::npos) << split;
}

TEST(PatchOutline, AnOutlineAFewMicrometresOffAHingeStillRunsAlongIt) {
  // Cutting leaves vertices a few micrometres off a hinge where Clipper
  // rounds an arc next to it (5 um on a solved square-to-disk design,
  // whose patch was then kept whole): far under a printer's dot. A tenth
  // of a millimetre is a broken hinge.
  Design d = example("pm_root");
  const Hinge h = coupler_hinge(d.mechanism);
  const Polygon2& poly = d.mechanism.patches[2].polygon;
  const size_t edge = edge_along(poly, h);
  EXPECT_NO_THROW(apply_outlines(d.mechanism, {{2, notched(poly, edge, 0.005)}}));
  const std::string message = error_message([&] { apply_outlines(d.mechanism, {{2, notched(poly, edge, 0.1)}}); });
  EXPECT_NE(message.find("broken hinge " + std::to_string(h.id)), std::string::npos) << message;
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
