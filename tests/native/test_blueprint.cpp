// The blueprint layout (paper section 4.5): each printed piece equals its
// patch, each tab lands on its hinge, each slit is long enough, nothing
// overlaps and everything is inside the margins, on A4 and on Letter.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "popup/blueprint.h"
#include "popup/collision.h"
#include "popup/motion.h"
#include "support.h"

namespace popup {
namespace {

struct Case {
  std::string design;
  Paper paper;
  bool fixture = false;  // tests/fixtures/designs rather than an example
  bool duplex = false;
};

// Every example, and solved designs that stretch the layout: one with pieces
// too big to fold in one, one whose ground is a 2 mm sliver with no room for
// the pull-tab's tab, a refined one (non-convex patches, one holding a
// slide's slit), and the bench pairs as `popup-book solve` makes them with
// its defaults (stored without their derived geometry; made again by
// scripts/solve_fixtures.py).
constexpr const char* kSolved[] = {"solved_car_robot",      "solved_balloon_rocket", "solved_egg_chick",
                                   "solved_caterpillar_butterfly", "solved_disk_triangle", "solved_square_disk",
                                   "solved_square_triangle", "solved_heart_rose"};

bool solved(const std::string& name) { return name.rfind("solved_", 0) == 0; }

std::vector<Case> cases() {
  std::vector<Case> out;
  for (Paper paper : {Paper::A4, Paper::Letter}) {
    for (const std::string& name : testing::example_names()) out.push_back({name, paper});
    for (const char* name : {"blueprint_unfoldable", "blueprint_sliver_ground", "blueprint_refined", "under_page"})
      out.push_back({name, paper, true});
    for (const char* name : kSolved) out.push_back({name, paper, true});
    if (paper == Paper::A4)
      for (const char* name : kSolved) out.push_back({name, paper, true, true});
  }
  return out;
}

void PrintTo(const Case& c, std::ostream* os) {
  *os << c.design << " on " << to_string(c.paper) << (c.duplex ? ", duplex" : "");
}

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  return info.param.design + "_" + to_string(info.param.paper) + (info.param.duplex ? "_duplex" : "");
}

std::vector<double> edge_lengths(const Polygon2& polygon) {
  std::vector<double> lengths;
  for (size_t i = 0; i < polygon.size(); ++i) lengths.push_back((polygon[(i + 1) % polygon.size()] - polygon[i]).norm());
  return lengths;
}

// True when two polygons have the same edge lengths in the same cyclic order
// (either way round), within the tolerance.
bool same_edges(const Polygon2& a, const Polygon2& b, double tolerance) {
  const std::vector<double> la = edge_lengths(a);
  std::vector<double> lb = edge_lengths(b);
  if (la.size() != lb.size()) return false;
  const size_t n = la.size();
  for (int direction : {1, -1}) {
    for (size_t shift = 0; shift < n; ++shift) {
      bool equal = true;
      for (size_t i = 0; i < n && equal; ++i) equal = std::abs(la[i] - lb[(shift + i) % n]) <= tolerance;
      if (equal) return true;
    }
    if (direction == 1) std::reverse(lb.begin(), lb.end());
  }
  return false;
}

Affine2 inverse(const Affine2& f) {
  Affine2 r;
  r.linear = f.linear.inverse();
  r.offset = -r.linear * f.offset;
  return r;
}

double distance_to_line(const Vec2& p, const Vec2& a, const Vec2& b) {
  return std::abs(cross(b - a, p - a)) / (b - a).norm();
}

std::vector<Polygon2> paper_of(const Piece& piece) {
  std::vector<Polygon2> parts;
  for (const PieceFace& f : piece.faces) parts.push_back(f.outline);
  for (const GlueTab& t : piece.tabs) parts.push_back(t.outline);
  return parts;
}

class BlueprintLayout : public ::testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    design = GetParam().fixture ? read_design(testing::fixture_path(GetParam().design)) : testing::example(GetParam().design);
    BlueprintOptions options;
    options.paper = GetParam().paper;
    options.duplex = GetParam().duplex;
    blueprint = layout_blueprint(design, options);
    for (const BlueprintPage& page : blueprint.pages)
      for (const Piece& piece : page.pieces) pieces.push_back(&piece);
  }
  // A patch's pieces: one, or its front and its reverse printed as two.
  std::vector<const Piece*> pieces_of_patch(int patch) const {
    std::vector<const Piece*> out;
    for (const Piece* p : pieces)
      if (p->patch == patch) out.push_back(p);
    return out;
  }
  std::vector<const PieceFace*> faces_of_patch(int patch) const {
    std::vector<const PieceFace*> out;
    for (const Piece* p : pieces_of_patch(patch)) {
      for (const PieceFace& f : p->faces) out.push_back(&f);
      for (const PieceFace& f : p->back_side) out.push_back(&f);  // duplex
    }
    return out;
  }
  Design design;
  Blueprint blueprint;
  std::vector<const Piece*> pieces;
};

TEST_P(BlueprintLayout, EveryPatchIsPrintedOnceWithFacesThatEqualIt) {
  std::set<int> parts;
  for (const Patch& patch : design.mechanism.patches) {
    const std::vector<const Piece*> own = pieces_of_patch(patch.id);
    ASSERT_FALSE(own.empty());
    // The ground is glued onto the book page with its back: front only.
    const std::vector<const PieceFace*> faces = faces_of_patch(patch.id);
    ASSERT_EQ(faces.size(), patch.role == PatchRole::Ground ? 1u : 2u) << own[0]->name;
    int sides = 0;
    for (const PieceFace* f : faces) sides += f->face > 0 ? 1 : 10;
    EXPECT_EQ(sides, faces.size() == 1 ? 1 : 11) << "front, and reverse, once each";
    // Two pieces only when the faces are printed apart, one each.
    EXPECT_TRUE(own.size() == 1 || (own.size() == 2 && own[0]->faces.size() == 1)) << own[0]->name;
    for (const Piece* piece : own) EXPECT_EQ(piece->part, own[0]->part);
    parts.insert(own[0]->part);
  }
  EXPECT_EQ(parts.size(), design.mechanism.patches.size());
  for (const Piece* piece : pieces) {
    const Patch& patch = design.mechanism.patches[piece->patch];
    for (const PieceFace& face : piece->faces) {
      EXPECT_TRUE(same_edges(face.outline, patch.polygon, 0.1)) << piece->name << " face " << face.face;
      // Front as seen from the front (no mirror on the sheet, whose y runs down), reverse mirrored.
      const double det = face.from_flat.linear.determinant();
      EXPECT_NEAR(std::abs(det), 1.0, 1e-9) << "true scale";
      EXPECT_EQ(det < 0, face.face > 0) << piece->name;
      for (size_t k = 0; k < patch.polygon.size(); ++k)
        EXPECT_LT((face.from_flat(patch.polygon[k]) - face.outline[face.face > 0 ? k : patch.polygon.size() - 1 - k]).norm(), 1e-6);
    }
  }
  EXPECT_EQ(*parts.begin(), 1);
  EXPECT_EQ(*parts.rbegin(), static_cast<int>(parts.size()));
  for (const Piece* piece : pieces)
    EXPECT_EQ(piece->part == 1, design.mechanism.patches[piece->patch].role == PatchRole::Ground) << piece->name;
}

TEST_P(BlueprintLayout, TwoSidedPiecesFoldOnAMountainLineAlongAnEdge) {
  int apart = 0;
  for (const Piece* piece : pieces) {
    int mountains = 0;
    for (const FoldLine& fold : piece->folds) {
      if (fold.kind != FoldKind::Mountain) continue;
      ++mountains;
      // The fold is an edge of both faces: they meet there, mirrored.
      for (const PieceFace& face : piece->faces) {
        bool on_edge = false;
        for (size_t k = 0; k < face.outline.size(); ++k) {
          const Vec2& a = face.outline[k];
          const Vec2& b = face.outline[(k + 1) % face.outline.size()];
          on_edge = on_edge || ((a - fold.line.a).norm() < 1e-6 && (b - fold.line.b).norm() < 1e-6) ||
                    ((a - fold.line.b).norm() < 1e-6 && (b - fold.line.a).norm() < 1e-6);
        }
        EXPECT_TRUE(on_edge) << piece->name;
      }
    }
    if (piece->faces.size() == 1 && design.mechanism.patches[piece->patch].role != PatchRole::Ground) {
      EXPECT_EQ(mountains, 0);
      ++apart;  // one face of a patch printed as two pieces
    } else if (piece->faces.size() == 2 && mountains == 0) {
      // Printed apart: the halves stand clear of each other (thin ones may
      // nest, so their paper is compared, on a 0.5 mm grid, not their boxes).
      const Polygon2& front = piece->faces[0].outline;
      const Polygon2& back = piece->faces[1].outline;
      Eigen::AlignedBox2d front_box, back_box;
      for (const Vec2& v : front) front_box.extend(v);
      for (const Vec2& v : back) back_box.extend(v);
      const Eigen::AlignedBox2d both = front_box.intersection(back_box);
      int shared = 0;
      if (!both.isEmpty())
        for (double x = both.min().x(); x <= both.max().x(); x += 0.5)
          for (double y = both.min().y(); y <= both.max().y(); y += 0.5) {
            const Vec2 p(x, y);
            shared += contains(front, p) && contains(back, p) && distance_to_boundary(front, p) > 0.25 &&
                      distance_to_boundary(back, p) > 0.25;
          }
      EXPECT_EQ(shared, 0) << piece->name;
      ++apart;
    } else {
      EXPECT_EQ(mountains, piece->faces.size() == 2 ? 1 : 0) << piece->name;
    }
  }
  // Every example folds; the design made for it does not.
  if (!GetParam().fixture) {
    EXPECT_EQ(apart, 0);
  }
  if (GetParam().design == "blueprint_unfoldable") {
    EXPECT_GT(apart, 0);
  }
}

// A patch printed with its reverse apart carries crosses at the same two
// points of the patch on both faces: pierced and laid on each other, they
// line the faces up. A folded piece needs none.
TEST_P(BlueprintLayout, FacesPrintedApartCarryRegistrationCrosses) {
  for (const Patch& patch : design.mechanism.patches) {
    std::vector<const Piece*> printed = pieces_of_patch(patch.id);
    bool folded = false;
    for (const Piece* piece : printed)
      for (const FoldLine& fold : piece->folds) folded = folded || fold.kind == FoldKind::Mountain;
    std::vector<std::pair<int, Vec2>> crosses;  // (face, point of the patch)
    for (const Piece* piece : printed)
      for (const Vec2& v : piece->registration)
        for (const PieceFace& face : piece->faces)
          if (contains(face.outline, v)) crosses.push_back({face.face, inverse(face.from_flat)(v)});
    if (folded || patch.role == PatchRole::Ground || GetParam().duplex) {  // duplex: the printer registers them
      EXPECT_TRUE(crosses.empty()) << "patch " << patch.id;
      continue;
    }
    ASSERT_EQ(crosses.size(), 4u) << "patch " << patch.id;
    for (const auto& [face, point] : crosses) {
      EXPECT_TRUE(contains(patch.polygon, point));
      int twins = 0;
      for (const auto& [other_face, other] : crosses) twins += other_face == -face && (other - point).norm() < 1e-6;
      EXPECT_EQ(twins, 1) << "patch " << patch.id;
    }
  }
}

TEST_P(BlueprintLayout, EveryTabSitsOnItsHingeAndFindsItsMark) {
  const Mechanism& m = design.mechanism;
  std::set<int> hinges_with_tabs;
  for (const Piece* piece : pieces) {
    for (const GlueTab& tab : piece->tabs) {
      // Its base is an edge of the tab and lies on an edge of one of the piece's faces.
      EXPECT_LT((tab.outline[0] - tab.base.a).norm(), 1e-9);
      EXPECT_LT((tab.outline[1] - tab.base.b).norm(), 1e-9);
      if (tab.hinge >= 0) {
        hinges_with_tabs.insert(tab.hinge);
        const Hinge& h = m.hinges[tab.hinge];
        ASSERT_TRUE(h.patches[0] == piece->patch || h.patches[1] == piece->patch) << tab.label;
        bool on_hinge = false;
        for (const PieceFace& face : piece->faces) {
          const Affine2 back = inverse(face.from_flat);
          const Vec2 a = back(tab.base.a), b = back(tab.base.b);
          const Line2 line{h.line[0], (h.line[1] - h.line[0]).normalized()};
          const double length = (h.line[1] - h.line[0]).norm();
          on_hinge = on_hinge || (distance_to_line(a, h.line[0], h.line[1]) < 1e-6 &&
                                  distance_to_line(b, h.line[0], h.line[1]) < 1e-6 && line.position(a) > -1e-6 &&
                                  line.position(a) < length + 1e-6 && line.position(b) > -1e-6 &&
                                  line.position(b) < length + 1e-6);
        }
        EXPECT_TRUE(on_hinge) << piece->name << " tab " << tab.label;
      }
      // A trapezoid, never over its own piece's faces.
      EXPECT_EQ(tab.outline.size(), 4u);
      for (const PieceFace& face : piece->faces)
        EXPECT_LT(overlap_area(tab.outline, face.outline), 0.01) << piece->name << " tab " << tab.label;
      // Exactly one mark with its label, on the piece it names, inside a face there.
      int marks = 0;
      for (const Piece* other : pieces)
        for (const GlueMark& mark : other->marks) {
          if (mark.label != tab.label) continue;
          ++marks;
          EXPECT_EQ(other->part, tab.destination_part);
          double inside = 0.0;
          for (const PieceFace& face : other->faces) inside = std::max(inside, overlap_area(mark.outline, face.outline));
          EXPECT_NEAR(inside, std::abs(signed_area(mark.outline)), 0.01) << tab.label;
          // A hinge tab covers its mark exactly; a flat one through a slit is glued beyond it.
          if (tab.hinge >= 0) {
            EXPECT_NEAR(std::abs(signed_area(mark.outline)), std::abs(signed_area(tab.outline)), 1e-6) << tab.label;
          } else {
            EXPECT_LE(std::abs(signed_area(mark.outline)), std::abs(signed_area(tab.outline)) + 1e-6) << tab.label;
          }
        }
      EXPECT_EQ(marks, 1) << tab.label;
    }
  }
  // Every hinge has a tab unless it is too short for one (taped), or the
  // hinge of the patches its two patches are glued onto makes it.
  if (!GetParam().fixture) {
    EXPECT_TRUE(blueprint.taped_hinges.empty());
  }
  for (int id : blueprint.taped_hinges) EXPECT_EQ(hinges_with_tabs.count(id), 0u);
  for (const Hinge& h : m.hinges) {
    if (hinges_with_tabs.count(h.id) ||
        std::count(blueprint.taped_hinges.begin(), blueprint.taped_hinges.end(), h.id))
      continue;
    const int ga = m.patches[h.patches[0]].glued_to, gb = m.patches[h.patches[1]].glued_to;
    bool hosts_hinged = false;
    for (const Hinge& other : m.hinges)
      hosts_hinged = hosts_hinged || (other.patches[0] == ga && other.patches[1] == gb) ||
                     (other.patches[0] == gb && other.patches[1] == ga);
    EXPECT_TRUE(ga >= 0 && gb >= 0 && hosts_hinged) << "hinge " << h.id << " has no tab";
  }
}

// The mark sits on the face the tab's piece swings towards as the pop-up opens.
TEST_P(BlueprintLayout, HingeMarksAreOnTheFaceTheHingedPieceOpensTowards) {
  const Mechanism& m = design.mechanism;
  for (const Piece* carrier : pieces)
    for (const GlueTab& tab : carrier->tabs) {
      if (tab.hinge < 0) continue;
      const Hinge& h = m.hinges[tab.hinge];
      const int destination = h.patches[0] == carrier->patch ? h.patches[1] : h.patches[0];
      const std::vector<const PieceFace*> faces = faces_of_patch(destination);
      if (faces.size() < 2) continue;
      // Independently of the layout: where the carrier's centre goes at mid-motion.
      const std::vector<Pose> poses = patch_poses(m, 0.5);
      Vec2 centre = Vec2::Zero();
      for (const Vec2& v : m.patches[carrier->patch].polygon) centre += v;
      centre /= static_cast<double>(m.patches[carrier->patch].polygon.size());
      const double z = (poses[destination].inverse() * poses[carrier->patch] * lift(centre)).z();
      for (const Piece* target : pieces_of_patch(destination))
        for (const GlueMark& mark : target->marks) {
          if (mark.label != tab.label) continue;
          // On the faces of the piece the mark is drawn on: a piece printed
          // apart is two, each laid out on its own.
          double on_front = 0.0, on_back = 0.0;
          for (const PieceFace& face : target->faces)
            (face.face > 0 ? on_front : on_back) += overlap_area(mark.outline, face.outline);
          const bool on_front_face = GetParam().duplex ? mark.side > 0 : on_front > on_back;  // duplex: one layer
          EXPECT_EQ(on_front_face, z > 0) << tab.label << " on " << target->name;
        }
    }
}

TEST_P(BlueprintLayout, SlitsAreAtLeastAsLongAsTheirSlidePatchIsWide) {
  const Mechanism& m = design.mechanism;
  for (const Slit& slit : m.slits) {
    const Patch& slide = m.patches[slit.slide_patch];
    // The slide patch's width is its hinge's length.
    double width = 0.0;
    for (const Hinge& h : m.hinges)
      if (h.patches[0] == slide.id || h.patches[1] == slide.id) width = (h.line[1] - h.line[0]).norm();
    ASSERT_GT(width, 0.0);
    int cuts = 0;
    for (const Piece* host_piece : pieces_of_patch(slit.patch))
    for (const SlitCut& cut : host_piece->slits) {
      const Piece& host = *host_piece;
      if (cut.slide_patch != slide.id) continue;
      ++cuts;
      EXPECT_GE(cut.line.length(), width) << host.name;
      EXPECT_GE(cut.line.length(), (slit.line[1] - slit.line[0]).norm() - 1e-9) << host.name;
      bool inside = false;
      for (const PieceFace& face : host.faces) {
        const Affine2 back = inverse(face.from_flat);
        // On the slit's own line, through each layer.
        inside = inside || (distance_to_line(back(cut.line.a), slit.line[0], slit.line[1]) < 1e-6 &&
                            distance_to_line(back(cut.line.b), slit.line[0], slit.line[1]) < 1e-6);
      }
      EXPECT_TRUE(inside) << host.name;
    }
    const int layers = GetParam().duplex ? 1 : static_cast<int>(faces_of_patch(slit.patch).size());
    EXPECT_EQ(cuts, layers) << "a slit on each layer of patch " << slit.patch;
  }
}

TEST_P(BlueprintLayout, NothingOverlapsAndAllIsInsideTheMargins) {
  const Eigen::AlignedBox2d area = blueprint.printable();
  EXPECT_NEAR(blueprint.width_mm, GetParam().paper == Paper::A4 ? 210.0 : 215.9, 1e-9);
  EXPECT_NEAR(blueprint.height_mm, GetParam().paper == Paper::A4 ? 297.0 : 279.4, 1e-9);
  for (const BlueprintPage& page : blueprint.pages) {
    ASSERT_FALSE(page.pieces.empty());
    for (size_t i = 0; i < page.pieces.size(); ++i) {
      const Piece& a = page.pieces[i];
      EXPECT_TRUE(area.contains(a.bounds)) << a.name;
      for (const Polygon2& part : paper_of(a))
        for (const Vec2& v : part) EXPECT_TRUE(area.contains(v)) << a.name << " at " << v.transpose();
      for (size_t k = i + 1; k < page.pieces.size(); ++k)
        for (const Polygon2& p : paper_of(a))
          for (const Polygon2& q : paper_of(page.pieces[k]))
            EXPECT_LT(overlap_area(p, q), 1e-6) << a.name << " and " << page.pieces[k].name;
    }
  }
  // Cut lines go round everything that is paper: every part's vertices lie on them.
  for (const Piece* piece : pieces) {
    ASSERT_FALSE(piece->cut.empty());
    double cut_length = 0.0;
    for (const Polygon2& loop : piece->cut) {
      EXPECT_GE(loop.size(), 3u);
      for (double l : edge_lengths(loop)) cut_length += l;
    }
    double perimeter = 0.0;
    for (const Polygon2& part : paper_of(*piece))
      for (double l : edge_lengths(part)) perimeter += l;
    double inner = 0.0;
    for (const FoldLine& f : piece->folds) inner += 2 * f.line.length();
    for (const Segment& s : piece->flap_edges) inner += 2 * s.length();
    EXPECT_NEAR(cut_length, perimeter - inner, 1e-6) << piece->name;
  }
}

// True when some point of the segment (sampled every 0.1 mm) lies inside the polygon.
bool covers(const Polygon2& polygon, const Segment& s) {
  const int n = std::max(2, static_cast<int>(s.length() / 0.1));
  for (int i = 0; i <= n; ++i)
    if (contains(polygon, s.a + (s.b - s.a) * (static_cast<double>(i) / n))) return true;
  return false;
}

// Walks the assembly steps in their order against the sheets and the design:
// every piece put on once, each joint made when both its pieces are on,
// each slide threaded when both are on and its slit is not glued over, the
// ground onto the page only after everything glued under it, and only when
// nothing swings below the page.
TEST_P(BlueprintLayout, TheStepsCanBeDoneInTheirOrder) {
  // The pieces each label joins, from the sheets: tabs and the areas they find.
  std::map<std::string, std::set<int>> joins;
  std::set<std::string> under_ground;
  for (const Piece* piece : pieces) {
    for (const GlueTab& tab : piece->tabs) joins[tab.label].insert({piece->part, tab.destination_part});
    for (const GlueMark& mark : piece->marks) {
      joins[mark.label].insert({piece->part, mark.from_part});
      if (piece->part == 1 && mark.underneath) under_ground.insert(mark.label);
    }
  }
  std::set<int> placed;
  std::set<std::string> made;
  bool on_page = false;
  int page_steps = 0;
  ASSERT_FALSE(blueprint.steps.empty());
  EXPECT_EQ(blueprint.steps.front().part, 1);
  for (size_t i = 0; i < blueprint.steps.size(); ++i) {
    const AssemblyStep& step = blueprint.steps[i];
    EXPECT_EQ(step.text.rfind(std::to_string(i + 1) + ". ", 0), 0u) << step.text;
    if (step.part > 0) {
      EXPECT_TRUE(placed.insert(step.part).second) << "piece " << step.part << " put on twice";
    }
    for (const std::string& label : step.joints) {
      EXPECT_TRUE(made.insert(label).second) << label << " made twice";
      for (int part : joins[label]) EXPECT_TRUE(placed.count(part)) << label << " joins piece " << part << " before it is on";
      EXPECT_FALSE(on_page && under_ground.count(label)) << label << " is glued under the ground after it is on the page";
    }
    for (int slide : step.threaded) {
      EXPECT_TRUE(placed.count(slide));
      for (const Piece* holder : pieces)
        for (const SlitCut& slit : holder->slits) {
          if (slit.slide_patch < 0 || !pieces_of_patch(slit.slide_patch).size() ||
              pieces_of_patch(slit.slide_patch).front()->part != slide)
            continue;
          EXPECT_TRUE(placed.count(holder->part)) << "slit in piece " << holder->part;
          for (const GlueMark& mark : holder->marks)
            EXPECT_FALSE(covers(mark.outline, slit.line) && made.count(mark.label))
                << "the slit for piece " << slide << " is glued over by " << mark.label;
        }
    }
    if (step.ground_onto_page) {
      ++page_steps;
      on_page = true;
      for (const std::string& label : under_ground) EXPECT_TRUE(made.count(label)) << label << " is under the ground";
    }
  }
  EXPECT_EQ(static_cast<int>(placed.size()), blueprint.piece_count() > 0 ? static_cast<int>(design.mechanism.patches.size()) : 0);
  for (const auto& [label, parts] : joins) EXPECT_TRUE(made.count(label)) << label << " is never made";
  // The page is under the ground only when nothing goes below it.
  CollisionOptions page;
  page.ground_collision = true;
  page.require_step_bound = false;
  bool below = false;
  for (const Collision& c : find_collisions(design.mechanism, page).collisions) below = below || c.patches[1] < 0;
  EXPECT_EQ(blueprint.free_standing, below);
  EXPECT_EQ(page_steps, below ? 0 : 1);
  if (below) {
    EXPECT_NE(blueprint.steps.front().text.find("stands free"), std::string::npos);
  }
  if (solved(GetParam().design)) {
    EXPECT_FALSE(blueprint.free_standing);  // solved with ground collision
  }
}

// Where two glue areas on one face of a piece overlap, the step that glues
// the second says what it lies over.
TEST_P(BlueprintLayout, StackedGlueAreasSayWhichLiesOnTop) {
  std::map<std::string, std::string> step_of;
  for (const AssemblyStep& step : blueprint.steps)
    for (const std::string& label : step.joints) step_of[label] = step.text;
  for (const Piece* piece : pieces)
    for (size_t i = 0; i < piece->marks.size(); ++i)
      for (size_t k = i + 1; k < piece->marks.size(); ++k) {
        const GlueMark &a = piece->marks[i], &b = piece->marks[k];
        if (a.label == b.label || a.own || b.own || a.underneath != b.underneath || a.side != b.side ||
            overlap_area(a.outline, b.outline) <= 1.5)
          continue;
        const bool b_later = std::stoi(b.label.substr(1)) > std::stoi(a.label.substr(1));
        const GlueMark& later = b_later ? b : a;
        const GlueMark& earlier = b_later ? a : b;
        EXPECT_NE(step_of[later.label].find("over piece " + std::to_string(earlier.from_part) + " where " + later.label +
                                            " and " + earlier.label + " overlap"),
                  std::string::npos)
            << step_of[later.label];
      }
}

// No glue closes a slit: neither a glue area nor a tab glued onto the
// piece (its mark) reaches a slit of that piece.
TEST_P(BlueprintLayout, NoGlueCoversASlit) {
  for (const Piece* piece : pieces)
    for (const SlitCut& slit : piece->slits)
      for (const GlueMark& mark : piece->marks) {
        if (mark.label == slit.tab_label) continue;  // the tab through it, glued just beyond
        EXPECT_FALSE(covers(mark.outline, slit.line)) << "piece " << piece->part << ": " << mark.label;
        double gap = 1e300;
        for (size_t i = 0; i < mark.outline.size(); ++i)
          gap = std::min(gap, distance_to_segment(mark.outline[i], slit.line.a, slit.line.b));
        EXPECT_GT(gap, 0.5) << "piece " << piece->part << ": " << mark.label << " comes within " << gap << " mm of a slit";
      }
}

// Tabs are deep enough to hold (CraftLimits), and name the piece they are
// glued onto, not their own.
TEST_P(BlueprintLayout, TabsAreDeepEnoughAndNameWhereTheyGo) {
  const CraftLimits craft;
  for (const Piece* piece : pieces)
    for (const GlueTab& tab : piece->tabs) {
      double depth = 0.0;
      for (const Vec2& v : tab.outline) depth = std::max(depth, distance_to_line(v, tab.base.a, tab.base.b));
      EXPECT_GE(depth, craft.min_tab_depth_mm - 1e-6) << "piece " << piece->part << " tab " << tab.label;
      EXPECT_NE(tab.destination_part, piece->part) << tab.label;
    }
}

// Every hinge that carries motion in a solved design is long enough to hold
// its axis: the search refuses shorter ones, so nothing is taped for it.
TEST_P(BlueprintLayout, WorkingHingesAreLongEnough) {
  if (!solved(GetParam().design)) return;
  const Mechanism& m = design.mechanism;
  for (const Hinge& h : m.hinges) {
    const bool on_hosts_hinge = m.patches[h.patches[0]].glued_to >= 0 && m.patches[h.patches[1]].glued_to >= 0;
    if (!on_hosts_hinge) {
      EXPECT_GE((h.line[1] - h.line[0]).norm(), CraftLimits{}.min_hinge_mm - 1e-9) << "hinge " << h.id;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Examples, BlueprintLayout, ::testing::ValuesIn(cases()), case_name);

// Duplex: each piece is one layer, its reverse over the same paper on the
// sheet's back; nothing folds double, and the sheets are fewer.
TEST_P(BlueprintLayout, DuplexPiecesAreOneLayerWithTheirReverseBehind) {
  if (!GetParam().duplex) return;
  BlueprintOptions folded;
  folded.paper = GetParam().paper;
  // Half the paper on the sheets' fronts: never more sheets (fewer, unless
  // one large piece sets the count either way).
  const Blueprint two_layers = layout_blueprint(design, folded);
  auto fronts = [](const Blueprint& b) {
    double paper = 0.0;
    for (const BlueprintPage& page : b.pages)
      for (const Piece& piece : page.pieces)
        for (const PieceFace& face : piece.faces) paper += std::abs(signed_area(face.outline));
    return paper;
  };
  EXPECT_LE(blueprint.pages.size(), two_layers.pages.size());
  EXPECT_LT(fronts(blueprint), 0.75 * fronts(two_layers));
  EXPECT_EQ(blueprint.page_count(), static_cast<int>(2 * blueprint.pages.size() + blueprint.assembly_pages.size()));
  for (const Piece* piece : pieces) {
    ASSERT_EQ(piece->faces.size(), 1u);
    for (const FoldLine& fold : piece->folds) EXPECT_EQ(fold.kind, FoldKind::Valley) << piece->name;
    if (design.mechanism.patches[piece->patch].role == PatchRole::Ground) continue;
    ASSERT_EQ(piece->back_side.size(), 1u) << piece->name;
    EXPECT_EQ(piece->back_side[0].face, -1);
    EXPECT_EQ(piece->back_side[0].outline, piece->faces[0].outline);
  }
}

TEST(Blueprint, AWorkingHingeShorterThanTheCraftMinimumIsRefused) {
  const std::string message =
      testing::error_message([] { read_design(testing::fixture_path("blueprint_tiny_hinges")); });
  EXPECT_NE(message.find("mm long: a working hinge needs at least 8 mm"), std::string::npos) << message;
  // The rule is the mechanism's: the same tree with h2 cut to 5 mm is refused, unless asked for less.
  LinkageTree tree = testing::example("pm_root").tree;
  std::vector<double>& p = tree.nodes[0].parameters;
  p[7] = p[6] + 5.0;  // h2: start, end
  EXPECT_NE(testing::error_message([&] { build_mechanism(tree); }).find("hinge h2 is 5 mm long"), std::string::npos)
      << testing::error_message([&] { build_mechanism(tree); });
  BuildOptions lenient;
  lenient.min_hinge_mm = 4.0;
  EXPECT_EQ(testing::error_message([&] { build_mechanism(tree, lenient); }), "");
}

TEST(Blueprint, ADesignThatSwingsBelowItsGroundStandsFree) {
  const Blueprint bp = layout_blueprint(read_design(testing::fixture_path("under_page")));
  EXPECT_TRUE(bp.free_standing);
  std::string text;
  for (const AssemblyStep& step : bp.steps) {
    EXPECT_FALSE(step.ground_onto_page);
    text += step.text + "\n";
  }
  EXPECT_NE(text.find("This pop-up stands free"), std::string::npos) << text;
  EXPECT_NE(text.find("do not glue piece 1 onto a book page"), std::string::npos) << text;
  EXPECT_EQ(text.find("glue piece 1 onto the book page"), std::string::npos) << text;
  EXPECT_EQ(text.find("Glue piece 1 onto the book page"), std::string::npos) << text;
}

TEST(Blueprint, PiecesPackOnFewSheets) {
  // The pieces of every example fit on at most twice the sheets their boxes' area needs.
  for (const std::string& name : testing::example_names()) {
    const Blueprint bp = layout_blueprint(testing::example(name));
    double boxes = 0.0;
    for (const BlueprintPage& page : bp.pages)
      for (const Piece& piece : page.pieces) boxes += piece.bounds.volume();
    const double sheet = bp.printable().volume();
    EXPECT_LE(static_cast<double>(bp.pages.size()), std::ceil(2.0 * boxes / sheet) + 1) << name;
  }
}

TEST(Blueprint, LetterAndA4DifferInSize) {
  const Design design = testing::example("figure9");
  BlueprintOptions letter;
  letter.paper = Paper::Letter;
  const Blueprint a = layout_blueprint(design), b = layout_blueprint(design, letter);
  EXPECT_GT(b.printable().sizes().x(), a.printable().sizes().x());
  EXPECT_LT(b.printable().sizes().y(), a.printable().sizes().y());
  EXPECT_EQ(a.piece_count(), b.piece_count());
  EXPECT_FALSE(a.assembly_pages.empty());
}

TEST(Blueprint, OppositeLinkagesAndThePullTabPassThroughSlits) {
  const Design design = testing::example("pm_on_pm_opposite");
  const Blueprint bp = layout_blueprint(design);
  int tab_slits = 0;
  for (const BlueprintPage& page : bp.pages)
    for (const Piece& piece : page.pieces)
      for (const SlitCut& slit : piece.slits)
        if (slit.slide_patch < 0) {
          ++tab_slits;
          EXPECT_GT(slit.needed_mm, 5.0) << piece.name;
          EXPECT_NEAR(slit.line.length(), slit.needed_mm + 2 * BlueprintOptions().slit_clearance_mm, 1e-9) << piece.name;
        }
  // The child's T2 (through the root's T3) and the pull-tab's T2 (through the ground, one layer).
  EXPECT_EQ(tab_slits, 2 + 1);
}

TEST(Blueprint, APatchWithNoRoomForATabIsPlacedEdgeToEdge) {
  const Blueprint bp = layout_blueprint(read_design(testing::fixture_path("blueprint_sliver_ground")));
  std::string text;
  for (const std::vector<std::string>& page : bp.assembly_pages)
    for (const std::string& line : page) text += line + " ";
  EXPECT_NE(text.find("flat onto the book page, its edge against the edge of piece 1"), std::string::npos) << text;
}

TEST(Blueprint, APieceLargerThanThePaperIsRefusedWithItsSize) {
  Design design = testing::example("pm_root");
  // Three times the size: 300 mm hinges.
  std::vector<double>& p = design.tree.nodes[0].parameters;
  for (size_t k = 1; k < p.size(); ++k) p[k] *= 3.0;
  design.mechanism = build_mechanism(design.tree);
  design.motion = {};
  const std::string message = testing::error_message([&] { layout_blueprint(design); });
  EXPECT_NE(message.find("piece "), std::string::npos) << message;
  EXPECT_NE(message.find(" mm, more than the 190.0 x 265.0 mm printable on a4"), std::string::npos) << message;
  EXPECT_NE(message.find("choose larger paper"), std::string::npos) << message;
}

TEST(Blueprint, BadOptionsAreRefused) {
  const Design design = testing::example("pm_root");
  BlueprintOptions options;
  options.dpi = 10;
  EXPECT_NE(testing::error_message([&] { layout_blueprint(design, options); }).find("dpi must be 30 to 1200"),
            std::string::npos);
  options = {};
  options.tab_depth_mm = 0.0;
  EXPECT_NE(testing::error_message([&] { layout_blueprint(design, options); }).find("tab depth"), std::string::npos);
  EXPECT_NE(testing::error_message([] { paper_from_string("a3"); }).find("unknown paper 'a3': choose a4 or letter"),
            std::string::npos);
}

TEST(Blueprint, TexturesResolveBesideTheDesignAndTabsShowTheFaceTheyCover) {
  Design design = testing::example("pm_on_pm_opposite");
  for (const Patch& p : design.mechanism.patches)
    for (const char* face : {"front", "back"})
      design.textures.push_back(TextureFile{p.id, std::string(face) == "front" ? 1 : -1,
                                            "t/" + std::to_string(p.id) + face + ".png", Vec2(-100, 100),
                                            Vec2(200, 200)});
  BlueprintOptions options;
  options.texture_directory = "designs";
  const Blueprint bp = layout_blueprint(design, options);
  int tabs = 0, through_slits = 0;
  for (const BlueprintPage& page : bp.pages)
    for (const Piece& piece : page.pieces) {
      for (const PieceFace& face : piece.faces) {
        EXPECT_EQ(face.texture, "designs/t/" + std::to_string(piece.patch) + (face.face > 0 ? "front" : "back") + ".png");
        EXPECT_EQ(face.texture_size, Vec2(200, 200));
      }
      for (const GlueTab& tab : piece.tabs) {
        if (!tab.covers_face) {
          ++through_slits;
          EXPECT_TRUE(tab.texture.empty());
          continue;
        }
        ++tabs;
        EXPECT_EQ(tab.texture, "designs/t/" + std::to_string(tab.destination_patch) +
                                   (tab.destination_face > 0 ? "front" : "back") + ".png");
        // Mapped back, the tab lies on the patch it is glued on.
        Polygon2 on_destination;
        const Eigen::Matrix2d inverse = tab.from_destination.linear.inverse();
        for (const Vec2& v : tab.outline) on_destination.push_back(inverse * (v - tab.from_destination.offset));
        EXPECT_NEAR(overlap_area(on_destination, design.mechanism.patches[tab.destination_patch].polygon),
                    std::abs(signed_area(tab.outline)), 1e-6)
            << piece.name << " " << tab.label;
      }
    }
  EXPECT_EQ(through_slits, 2);  // the child's T2 and the pull-tab's
  EXPECT_EQ(tabs, 10);  // twelve hinges, two made by their hosts
}

}  // namespace
}  // namespace popup
