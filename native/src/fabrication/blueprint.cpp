// The blueprint's stages, each in its own file: the joints between pieces
// (blueprint_joints), the pieces themselves (blueprint_pieces), packing them
// onto sheets (blueprint_packing) and the building order with its printed
// steps (blueprint_assembly); the plane geometry they share is in
// blueprint_geometry.
#include "popup/blueprint.h"

#include <algorithm>
#include <cmath>

#include "blueprint_assembly.h"
#include "blueprint_joints.h"
#include "blueprint_packing.h"
#include "blueprint_pieces.h"
#include "popup/error.h"

namespace popup {

const char* to_string(Paper paper) { return paper == Paper::A4 ? "a4" : "letter"; }

Paper paper_from_string(const std::string& name) {
  if (name == "a4" || name == "A4") return Paper::A4;
  if (name == "letter" || name == "Letter") return Paper::Letter;
  throw Error("unknown paper '" + name + "': choose a4 or letter");
}

const char* to_string(FoldKind kind) { return kind == FoldKind::Mountain ? "mountain" : "valley"; }

void BlueprintOptions::validate() const {
  auto check = [](bool ok, const std::string& message) {
    if (!ok) throw Error("blueprint: " + message);
  };
  check(margin_mm >= 0 && margin_mm <= 40, "margin must be 0 to 40 mm");
  check(footer_mm >= 8 && footer_mm <= 40, "footer must be 8 to 40 mm");
  check(gap_mm >= 1 && gap_mm <= 20, "the gap between pieces must be 1 to 20 mm");
  check(tab_depth_mm >= craft.min_tab_depth_mm && tab_depth_mm <= 30,
        "tab depth must be " + std::to_string(std::lround(craft.min_tab_depth_mm)) + " to 30 mm (a shallower tab does not hold)");
  check(tab_angle_deg >= 30 && tab_angle_deg <= 90, "tab angle must be 30 to 90 degrees");
  check(slit_clearance_mm >= 0 && slit_clearance_mm <= 10, "slit clearance must be 0 to 10 mm");
  check(slit_inset_mm >= 1 && slit_inset_mm <= 20, "slit inset must be 1 to 20 mm");
  check(dpi >= 30 && dpi <= 1200, "dpi must be 30 to 1200, not " + std::to_string(dpi));
}

int Blueprint::piece_count() const {
  int n = 0;
  for (const BlueprintPage& page : pages) n += static_cast<int>(page.pieces.size());
  return n;
}

Eigen::AlignedBox2d Blueprint::printable() const {
  return Eigen::AlignedBox2d(Vec2(margin_mm, margin_mm), Vec2(width_mm - margin_mm, height_mm - margin_mm - footer_mm));
}

double Blueprint::fill() const {
  double used = 0.0;
  for (const BlueprintPage& page : pages)
    for (const Piece& piece : page.pieces) {
      for (const PieceFace& face : piece.faces) used += std::abs(signed_area(face.outline));
      for (const GlueTab& tab : piece.tabs) used += std::abs(signed_area(tab.outline));
    }
  const double sheets = static_cast<double>(pages.size()) * printable().volume();
  return sheets > 0 ? used / sheets : 0.0;
}

double overlap_area(const Polygon2& a, const Polygon2& b) {
  double area = 0.0;
  for (const std::array<int, 3>& t : triangulate(b))
    area += intersection_area_with_convex(a, Polygon2{b[t[0]], b[t[1]], b[t[2]]});
  return area;
}

using namespace blueprint_detail;

Blueprint layout_blueprint(const Design& design, const BlueprintOptions& options) {
  options.validate();
  const Mechanism& m = design.mechanism;
  if (m.patches.empty()) throw Error("blueprint: the design has no patches");
  Blueprint bp;
  bp.paper = options.paper;
  bp.width_mm = options.paper == Paper::A4 ? 210.0 : 215.9;
  bp.height_mm = options.paper == Paper::A4 ? 297.0 : 279.4;
  bp.margin_mm = options.margin_mm;
  bp.footer_mm = options.footer_mm;
  bp.dpi = options.dpi;
  bp.min_text_mm = options.craft.min_text_mm;
  bp.duplex = options.duplex;
  bp.book_width_mm = design.page_width_mm;
  bp.book_height_mm = design.page_height_mm;
  const Eigen::AlignedBox2d area = bp.printable();
  const double width = area.sizes().x(), height = area.sizes().y();
  if (width < 50 || height < 50) throw Error("blueprint: the margins leave no room on the paper");
  int ground = 0, deepest = -1;
  for (const Patch& p : m.patches)
    if (p.role == PatchRole::Ground) ground = p.id;
  const double below = depth_below_ground(design, deepest);
  bp.free_standing = below > 0.0;

  BlueprintJoints plan(design, options);
  auto under_ground = [&](const Joint& j) { return j.destination == ground && j.mark_face < 0; };
  // Numbered once in the design's order to see which patches are glued under
  // the ground (on before the ground goes onto the page), then for good.
  std::vector<int> order(m.patches.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  plan.number(order);
  std::vector<bool> early(m.patches.size(), false), late(m.patches.size(), false);
  for (const Joint& j : plan.joints)
    if (under_ground(j)) early[j.carrier] = true;
  for (const auto& [patch, host] : plan.butted)
    if (host == ground) late[patch] = true;  // laid on the book page beside the ground
  order = building_order(m, early, late);
  plan.number(order);
  std::stable_sort(plan.joints.begin(), plan.joints.end(), [&](const Joint& a, const Joint& b) {
    return std::max(plan.part_of[a.carrier], plan.part_of[a.destination]) <
           std::max(plan.part_of[b.carrier], plan.part_of[b.destination]);
  });
  for (size_t i = 0; i < plan.joints.size(); ++i) plan.joints[i].label = "A" + std::to_string(i + 1);

  const PieceMaker pieces_of(plan);
  std::vector<Piece> pieces;
  for (int patch : order)
    for (Piece& piece : pieces_of.make_pieces(patch, width, height)) {
      attach_textures(piece, design.textures, options.texture_directory);
      pieces.push_back(piece);
    }
  bp.pages = pack(pieces, area, options.gap_mm);
  for (size_t sheet = 0; sheet < bp.pages.size(); ++sheet)
    for (const Piece& piece : bp.pages[sheet].pieces)
      for (std::string& problem : pieces_of.craft_problems(piece))
        bp.craft_problems.push_back({piece.part, problem + " (sheet " + std::to_string(sheet + 1) + ")"});
  bp.ground_on_page = m.patches[ground].polygon;
  for (int patch : order)
    if (early[patch] || late[patch]) bp.with_ground_on_page.push_back({plan.part_of[patch], m.patches[patch].polygon});
  bp.taped_hinges = plan.taped;
  write_steps(bp, plan, order, ground, below, deepest);
  paginate(bp, height);
  return bp;
}

}  // namespace popup
