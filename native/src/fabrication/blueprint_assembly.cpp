#include "blueprint_assembly.h"

#include <algorithm>
#include <sstream>

#include "blueprint_geometry.h"
#include "popup/collision.h"
#include "popup/flat_state.h"
#include "popup/motion.h"
#include "popup/polygon_booleans.h"

namespace popup::blueprint_detail {

namespace {

constexpr size_t kLineChars = 112;  // assembly text wrap width

std::vector<std::string> wrap(const std::string& text, size_t width, const std::string& indent) {
  std::vector<std::string> lines;
  std::istringstream words(text);
  std::string word, line;
  while (words >> word) {
    if (!line.empty() && line.size() + 1 + word.size() > width) {
      lines.push_back(line);
      line = indent;
    }
    line += (line.empty() || line == indent ? "" : " ") + word;
  }
  if (!line.empty()) lines.push_back(line);
  return lines;
}

const char* face_name(int face) { return face > 0 ? "front" : "back"; }

// The patches joined to each patch: hinged to it, glued onto it or it onto them.
std::vector<std::vector<int>> neighbours(const Mechanism& m) {
  std::vector<std::vector<int>> out(m.patches.size());
  auto join = [&](int a, int b) {
    out[a].push_back(b);
    out[b].push_back(a);
  };
  for (const Hinge& h : m.hinges) join(h.patches[0], h.patches[1]);
  for (const Patch& p : m.patches)
    if (p.glued_to >= 0) join(p.id, p.glued_to);
  return out;
}

// Pairs (inner, outer) of patches glued onto one face of one host where they
// overlap: the inner lies nearer the host (in the flat layout's stacking,
// which the painted faces follow), so it goes on first.
std::vector<std::pair<int, int>> stacked_glue(const Mechanism& m) {
  const FlatLayout flat = flat_layout(m, FlatState::Untransformed);
  // A point where both lie on their host, if they overlap there.
  auto overlap_point = [&](const Patch& a, const Patch& b, Vec2& point) {
    for (const Polygon2& ab : intersection(a.polygon, b.polygon))
      for (const Polygon2& shared : intersection(ab, m.patches[a.glued_to].polygon)) {
        if (std::abs(signed_area(shared)) < 0.5) continue;
        const std::array<int, 3> t = triangulate(shared).front();
        point = (shared[t[0]] + shared[t[1]] + shared[t[2]]) / 3.0;
        return true;
      }
    return false;
  };
  std::vector<std::pair<int, int>> out;
  for (const Patch& a : m.patches)
    for (const Patch& b : m.patches) {
      if (a.id >= b.id || a.glued_to < 0 || a.glued_to != b.glued_to || a.glued_side != b.glued_side) continue;
      Vec2 point;
      if (!overlap_point(a, b, point)) continue;
      const std::vector<int> layers = flat.layers_at(point);
      auto depth = [&](int id) {  // layers between it and the host
        const auto at = std::find(layers.begin(), layers.end(), id);
        const auto host_at = std::find(layers.begin(), layers.end(), a.glued_to);
        return at == layers.end() || host_at == layers.end() ? 0L : std::abs(at - host_at);
      };
      if (depth(a.id) <= depth(b.id)) out.push_back({a.id, b.id});
      else out.push_back({b.id, a.id});
    }
  return out;
}

}  // namespace

double depth_below_ground(const Design& design, int& deepest) {
  deepest = -1;
  const Mechanism& m = design.mechanism;
  CollisionOptions check;
  check.ground_collision = true;
  check.require_step_bound = false;
  bool below = false;
  for (const Collision& c : find_collisions(m, check).collisions) below = below || c.patches[1] < 0;
  if (!below) return 0.0;
  double depth = 0.0;
  for (const std::vector<Pose>& sample : opening_poses(design))
    for (const Patch& p : m.patches)
      for (const Vec2& v : p.polygon) {
        const double z = (sample[p.id] * lift(v)).z();
        if (-z > depth) depth = -z, deepest = p.id;
      }
  return depth;
}

std::vector<int> building_order(const Mechanism& m, const std::vector<bool>& early, const std::vector<bool>& late) {
  const std::vector<std::vector<int>> joined = neighbours(m);
  const std::vector<std::pair<int, int>> stacked = stacked_glue(m);
  const size_t n = m.patches.size();
  std::vector<bool> placed(n, false);
  std::vector<int> order;
  for (const Patch& p : m.patches)
    if (p.role == PatchRole::Ground) order.push_back(p.id), placed[p.id] = true;
  while (order.size() < n) {
    bool early_left = false;
    for (size_t i = 0; i < n; ++i) early_left = early_left || (early[i] && !placed[i]);
    int best = -1;
    for (int pass = 0; pass < 2 && best < 0; ++pass)  // the second pass: no joined one left (a loose part)
      for (size_t i = 0; i < n; ++i) {
        if (placed[i] || (late[i] && early_left && pass == 0)) continue;
        bool ready = pass == 1;
        for (int k : joined[i]) ready = ready || placed[k];
        for (const auto& [inner, outer] : stacked) ready = ready && !(outer == static_cast<int>(i) && !placed[inner]);
        if (!ready) continue;
        if (best < 0 || (early[i] && !early[best])) best = static_cast<int>(i);
      }
    if (best < 0)  // only a cycle of stacking rules is left: take the design's order
      for (size_t i = 0; i < n && best < 0; ++i)
        if (!placed[i]) best = static_cast<int>(i);
    order.push_back(best);
    placed[best] = true;
  }
  return order;
}

void write_steps(Blueprint& bp, const BlueprintJoints& plan, const std::vector<int>& order, int ground, double below,
                 int deepest) {
  const Mechanism& m = plan.m;
  auto part = [&](int patch) { return plan.part_of[patch]; };
  auto piece = [](int n) { return "piece " + std::to_string(n); };
  auto made_at = [&](const Joint& j) { return std::max(part(j.carrier), part(j.destination)); };
  int page_after = 1;  // the ground goes onto the page after this part's step
  std::vector<int> under;
  for (const Joint& j : plan.joints)
    if (j.destination == ground && j.mark_face < 0) {
      page_after = std::max(page_after, made_at(j));
      under.push_back(part(j.carrier));
    }
  std::sort(under.begin(), under.end());
  under.erase(std::unique(under.begin(), under.end()), under.end());

  std::vector<std::string> text;
  auto line = [&](const std::string& s) {
    const std::vector<std::string> lines = wrap(s, kLineChars, "    ");
    text.insert(text.end(), lines.begin(), lines.end());
  };
  line("Print at 100% (no 'fit to page'): the scale bar on every sheet must measure 50 mm.");
  line("Cut every piece out along the solid black lines, and cut the slits (short black lines inside pieces).");
  if (bp.duplex)
    line("Print double-sided, flipping on the long edge: held to the light, the crosses in the corners of each sheet "
         "meet. Every piece is one layer, printed on both sides. Crease every glue tab along its blue dashed valley line.");
  else
    line("Two-sided pieces: fold along the red dash-dot mountain line, blank sides together, and glue the two halves "
         "back to back. Then crease every glue tab along its blue dashed valley line.");
  std::string apart;
  for (const BlueprintPage& page : bp.pages)
    for (const Piece& printed : page.pieces)
      if (!printed.registration.empty() && apart.find(" " + std::to_string(printed.part) + ",") == std::string::npos)
        apart += " " + std::to_string(printed.part) + ",";
  if (!apart.empty()) {
    apart.pop_back();
    line("Pieces printed with their reverse apart (" + apart.substr(1) + "): cut out both halves, pierce the two small "
         "crosses on each with a pin, and glue the halves blank side to blank side with the pin holes on each other.");
  }
  line("A tab labelled A1 (\"onto 3\") is glued onto the grey area labelled A1 on piece 3. Glue on the tab's blank "
       "side, and keep glue off the slits. Do the steps in their order.");
  text.push_back("");

  Eigen::AlignedBox2d ground_box;
  for (const Vec2& v : bp.ground_on_page) ground_box.extend(v);
  const std::string onto_page = "glue piece 1 onto the book page (" + fmt(bp.book_width_mm, 0) + " x " +
                                fmt(bp.book_height_mm, 0) + " mm) as the diagram shows, its box " +
                                fmt(ground_box.min().x() + 0.5 * bp.book_width_mm) + " mm from the page's left edge and " +
                                fmt(ground_box.min().y() + 0.5 * bp.book_height_mm) +
                                " mm from its bottom edge, the page lying open and flat";
  std::vector<const Joint*> made;  // so far, to say what lies over what
  auto add = [&](AssemblyStep step, const std::string& what) {
    step.text = std::to_string(bp.steps.size() + 1) + ". " + what;
    line(step.text);
    bp.steps.push_back(step);
  };
  for (size_t i = 0; i < order.size(); ++i) {
    const int n = static_cast<int>(i) + 1;
    AssemblyStep step;
    step.part = n;
    if (n == 1) {
      if (bp.free_standing) {
        add(step, "Piece 1 is the ground. This pop-up stands free: as it moves, " + piece(part(deepest)) +
                      " swings " + fmt(below, 0) + " mm below piece 1, so do not glue piece 1 onto a book page or a "
                      "card. Build it in your hands, and show it held by the edges of piece 1 or laid across two "
                      "books with the space under it clear.");
      } else if (page_after == 1) {
        step.ground_onto_page = true;
        add(step, "Piece 1 is the ground: " + onto_page + ".");
      } else {
        add(step, "Piece 1 is the ground: keep it loose for now; pieces glued under it go on first.");
      }
      continue;
    }
    std::vector<std::string> actions;
    for (const Joint& j : plan.joints) {
      if (made_at(j) != n) continue;
      const int cp = part(j.carrier), dp = part(j.destination);
      std::string where = std::string("the ") + face_name(j.mark_face) + " of " + piece(dp) + " at " + j.label;
      if (dp == 1 && j.mark_face < 0 && !bp.free_standing) where += " (piece 1 is not on the book page yet)";
      std::string s;
      switch (j.kind) {
        case Joint::HingeTab:
          s = "glue tab " + j.label + " of " + piece(cp) + " onto " + where + " (a hinge: leave the crease free)";
          break;
        case Joint::GlueArea:
          s = "glue the " + std::string(face_name(j.carrier_face)) + " area " + j.label + " of " + piece(cp) +
              " flat onto " + where;
          break;
        case Joint::FlatTab:
          s = "glue the flat tab " + j.label + " of " + piece(cp) + " onto " + where + ", edges meeting on the hinge line";
          break;
        case Joint::SlitTab:
          s = "push the tab " + j.label + " of " + piece(cp) + " through the slit in " + piece(dp) +
              " and glue it onto " + where;
          break;
      }
      // Where glue areas stack, the later lies on top.
      for (const Joint* k : made)
        if (k->destination == j.destination && k->mark_face == j.mark_face && overlap_area(j.mark, k->mark) > 1.0)
          s += ", over " + piece(part(k->carrier)) + " where " + j.label +
               " and " + k->label + " overlap";
      made.push_back(&j);
      step.joints.push_back(j.label);
      actions.push_back(s);
    }
    for (int id : plan.taped) {
      const Hinge& h = m.hinges[id];
      const int pa = part(h.patches[0]), pb = part(h.patches[1]);
      if (std::max(pa, pb) != n) continue;
      actions.push_back("tape " + piece(std::min(pa, pb)) + " and " + piece(std::max(pa, pb)) +
                        " together along their hinge (" + fmt((h.line[1] - h.line[0]).norm()) +
                        " mm, no room for a glue tab): tape on both faces, the edges just apart");
    }
    for (const auto& [patch, host] : plan.butted) {
      const int pa = part(patch), pb = part(host);
      if (std::max(pa, pb) != n) continue;
      actions.push_back(pb == 1 ? "glue " + piece(pa) + " flat onto the book page, its edge against the edge of piece 1"
                                : "tape " + piece(pa) + " to " + piece(pb) + " edge to edge, flat (no room for a glue tab)");
    }
    for (const Slit& slit : m.slits) {
      const int slide = part(slit.slide_patch), holder = part(slit.patch);
      if (std::max(slide, holder) != n) continue;
      step.threaded.push_back(slide);
      actions.push_back("thread the free end of " + piece(slide) + " through its slit in " + piece(holder));
    }
    std::string s = "Piece " + std::to_string(n) + " (" + plan.patch_name(order[i]) + "):";
    for (size_t k = 0; k < actions.size(); ++k) s += (k ? "; " : " ") + actions[k];
    add(step, s + (actions.empty() ? " it is joined by the next pieces." : "."));
    if (n == page_after && n > 1 && !bp.free_standing) {
      AssemblyStep page;
      page.ground_onto_page = true;
      std::string with;
      for (size_t k = 0; k < under.size(); ++k)
        with += (k ? (k + 1 == under.size() ? " and " : ", ") : "") + std::to_string(under[k]);
      std::string u = onto_page;
      u[0] = 'G';
      // Paper glued under the ground may reach past it on the page: it is glued down too, not left loose.
      add(page, u + ", together with " + (under.size() > 1 ? "pieces " : "piece ") + with +
                    " glued under it: glue " + (under.size() > 1 ? "their backs" : "its back") + " onto the page too, where " +
                    (under.size() > 1 ? "they reach" : "it reaches") + " past piece 1.");
    }
  }
  std::string tab_parts;
  for (size_t i = 0; i < order.size(); ++i)
    if (m.patches[order[i]].role == PatchRole::Tab) tab_parts += (tab_parts.empty() ? "" : ", ") + std::to_string(i + 1);
  if (!tab_parts.empty())
    line("The pull-tab is pieces " + tab_parts + ": with the book open, push and pull its handle to transform the pop-up.");
  bp.assembly_pages = {text};
}

void paginate(Blueprint& bp, double height) {
  const std::vector<std::string> text = bp.assembly_pages.front();
  bp.assembly_pages.clear();
  if (bp.free_standing) bp.assembly_diagram_mm = 0.0;
  const double text_height = height - bp.assembly_title_mm;
  auto pages_at = [&](double line_mm) {
    const size_t first = static_cast<size_t>(std::max(1.0, (text_height - bp.assembly_diagram_mm) / line_mm));
    const size_t later = static_cast<size_t>(std::max(1.0, text_height / line_mm));
    return text.size() <= first ? 1 : 1 + (text.size() - first + later - 1) / later;
  };
  // The first of these that needs the fewest pages: closer lines, then a smaller diagram.
  const double diagram = bp.assembly_diagram_mm;
  std::vector<std::pair<double, double>> layouts{{bp.assembly_line_mm, diagram}, {4.0, diagram}};
  if (diagram > 0) layouts.insert(layouts.end(), {{4.0, 0.75 * diagram}, {4.0, 0.6 * diagram}});
  size_t fewest = SIZE_MAX;
  std::pair<double, double> chosen = layouts.front();
  for (const auto& [line_mm, diagram_mm] : layouts) {
    bp.assembly_diagram_mm = diagram_mm;
    const size_t pages = pages_at(line_mm);
    if (pages < fewest) fewest = pages, chosen = {line_mm, diagram_mm};
  }
  bp.assembly_line_mm = chosen.first;
  bp.assembly_diagram_mm = chosen.second;
  const size_t first_lines =
      static_cast<size_t>(std::max(1.0, (text_height - bp.assembly_diagram_mm) / bp.assembly_line_mm));
  const size_t later_lines = static_cast<size_t>(std::max(1.0, text_height / bp.assembly_line_mm));
  for (size_t at = 0; at < text.size();) {
    const size_t take = std::min(text.size() - at, bp.assembly_pages.empty() ? first_lines : later_lines);
    bp.assembly_pages.emplace_back(text.begin() + static_cast<long>(at), text.begin() + static_cast<long>(at + take));
    at += take;
  }
}

}  // namespace popup::blueprint_detail
