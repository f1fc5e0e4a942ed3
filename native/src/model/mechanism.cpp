#include "popup/mechanism.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "popup/error.h"

namespace popup {

namespace {

// The two hinges of each patch of a four-bar: T1 (h1, h4), T2 (h1, h2),
// T3 (h2, h3), T4 (h3, h4); hinge k joins T(k) and T(k mod 4 + 1).
constexpr int kPatchHinges[4][2] = {{0, 3}, {0, 1}, {1, 2}, {2, 3}};

Vec2 rotated(const Vec2& v, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

std::string fmt(double value) {
  std::ostringstream out;
  out.precision(4);
  out << value;
  return out.str();
}

class Builder {
 public:
  Builder(const LinkageTree& tree, const BuildOptions& options) : tree_(tree), options_(options) {}

  Mechanism build() {
    tree_.validate_structure();
    node_bar_.assign(tree_.nodes.size(), -1);
    node_patches_.assign(tree_.nodes.size(), {-1, -1, -1, -1});
    for (size_t i = 0; i < tree_.nodes.size(); ++i) {
      const LinkageNode& node = tree_.nodes[i];
      const int id = static_cast<int>(i);
      switch (node.type) {
        case NodeType::PM:
        case NodeType::VM:
          if (i == 0)
            build_root(id);
          else
            build_child(id, node.type, node.parent, node.parent_hinge, node.host_patch, node.linkage,
                        node.reverse, node.parameters);
          break;
        case NodeType::SM: build_slider(id); break;
        case NodeType::EP: build_extended(id); break;
      }
    }
    if (tree_.pull_tab.enabled) build_pull_tab();
    settle_glued_sides();
    if (options_.check_motion) check_motion_constraints();
    return std::move(m_);
  }

 private:
  const LinkageTree& tree_;
  BuildOptions options_;
  Mechanism m_;
  std::vector<int> node_bar_;
  std::vector<std::array<int, 4>> node_patches_;
  // Patches glued onto another: (patch, the patch whose motion decides the side).
  std::vector<std::pair<int, int>> glue_side_from_;

  [[noreturn]] void fail(int node, const std::string& message) const {
    if (node < 0) throw Error("pull-tab: " + message);
    throw Error("linkage tree node " + std::to_string(node) + " (" + to_string(tree_.nodes[node].type) +
                "): " + message);
  }

  int add_patch(PatchRole role, int node, int index, Polygon2 polygon, int body, int glued_to) {
    polygon = remove_duplicate_vertices(polygon, 1e-9);
    if (signed_area(polygon) < 0) std::reverse(polygon.begin(), polygon.end());
    const std::string name = index > 0 ? "patch T" + std::to_string(index) : "its patch";
    if (polygon.size() < 3 || !is_simple(polygon, 1e-9)) fail(node, name + " is degenerate or self-intersecting");
    if (std::abs(signed_area(polygon)) < options_.min_patch_area_mm2)
      fail(node, name + " has an area of " + fmt(std::abs(signed_area(polygon))) + " mm^2, below the minimum " +
                     fmt(options_.min_patch_area_mm2));
    for (size_t k = 0; k < polygon.size(); ++k)
      if ((polygon[(k + 1) % polygon.size()] - polygon[k]).norm() < options_.min_edge_mm)
        fail(node, name + " has an edge shorter than " + fmt(options_.min_edge_mm) + " mm");
    Patch patch;
    patch.id = static_cast<int>(m_.patches.size());
    patch.role = role;
    patch.node = node;
    patch.index = index;
    patch.polygon = std::move(polygon);
    patch.body = body;
    patch.glued_to = glued_to;
    m_.patches.push_back(std::move(patch));
    return m_.patches.back().id;
  }

  void add_hinge(int a, int b, const Vec2& p, const Vec2& q, int node, int index) {
    Hinge hinge;
    hinge.id = static_cast<int>(m_.hinges.size());
    hinge.patches[0] = a;
    hinge.patches[1] = b;
    hinge.line[0] = p;
    hinge.line[1] = q;
    hinge.node = node;
    hinge.index = index;
    m_.hinges.push_back(hinge);
  }

  void check_working_hinge(int node, const std::string& name, const Vec2& a, const Vec2& b) const {
    const double length = (b - a).norm();
    if (length < options_.min_hinge_mm)
      fail(node, name + " is " + fmt(length) + " mm long: a working hinge needs at least " +
                     fmt(options_.min_hinge_mm) + " mm of crease to hold its axis");
  }

  // Reads 8 positions (start, end per hinge), each hinge's start before its end.
  std::array<std::array<double, 2>, 4> segments(int node, const std::vector<double>& p, size_t first,
                                                bool radii) const {
    std::array<std::array<double, 2>, 4> out{};
    for (int k = 0; k < 4; ++k) {
      out[k] = {p[first + 2 * k], p[first + 2 * k + 1]};
      if (out[k][1] - out[k][0] < options_.min_edge_mm)
        fail(node, "hinge h" + std::to_string(k + 1) + " must end at least " + fmt(options_.min_edge_mm) +
                       " mm after it starts (start " + fmt(out[k][0]) + ", end " + fmt(out[k][1]) + ")");
      if (radii && out[k][0] < 0)
        fail(node, "hinge h" + std::to_string(k + 1) + " starts at radius " + fmt(out[k][0]) +
                       ": V-fold vertices lie on rays from the apex (radius >= 0)");
    }
    return out;
  }

  void check_pm_distances(int node, double d2, double d3) const {
    if (d2 < options_.min_edge_mm || d3 - d2 < options_.min_edge_mm)
      fail(node, "PM hinge distances need 0 < d2 < d3 (with at least " + fmt(options_.min_edge_mm) +
                     " mm between lines); got d2 = " + fmt(d2) + ", d3 = " + fmt(d3));
  }

  void check_vm_angles(int node, double beta, double alpha) const {
    const double one_degree = deg2rad(1.0);
    if (std::abs(beta) < one_degree || std::abs(alpha) < one_degree || (beta > 0) != (alpha > 0) ||
        std::abs(beta) + std::abs(alpha) > kPi - one_degree)
      fail(node, "V-fold angles need beta and alpha of one sign, each at least 1 degree, together under 179; got beta = " +
                     fmt(rad2deg(beta)) + ", alpha = " + fmt(rad2deg(alpha)));
  }

  // Adds T1..T4 and h1..h4 of a four-bar whose lines are known; T1 and T2
  // may be glued onto existing patches (a hinge linkage).
  void add_four_bar(FourBar bar, int node, PatchRole role, const std::array<std::array<double, 2>, 4>& seg,
                    int t1_glued_to, int t2_glued_to) {
    std::array<Vec2, 4> starts, ends;
    for (int k = 0; k < 4; ++k) {
      starts[k] = bar.hinge_lines[k].at(seg[k][0]);
      ends[k] = bar.hinge_lines[k].at(seg[k][1]);
    }
    std::array<int, 4> ids{};
    for (int i = 0; i < 4; ++i) {
      const int a = kPatchHinges[i][0], b = kPatchHinges[i][1];
      Polygon2 quad{starts[a], ends[a], ends[b], starts[b]};
      const int glued = i == 0 ? t1_glued_to : i == 1 ? t2_glued_to : -1;
      const PatchRole patch_role = (role == PatchRole::Mechanism && node == 0 && i == 0) ? PatchRole::Ground : role;
      ids[i] = add_patch(patch_role, node, i + 1, quad, bar.bodies[i], glued);
    }
    for (int k = 0; k < 4; ++k) {
      const bool on_parent_hinge = k == 0 && t1_glued_to >= 0 && t2_glued_to >= 0;
      if (!on_parent_hinge) check_working_hinge(node, "hinge h" + std::to_string(k + 1), starts[k], ends[k]);
      add_hinge(ids[k], ids[(k + 1) % 4], starts[k], ends[k], node, k + 1);
    }
    if (t1_glued_to >= 0) glue_side_from_.push_back({ids[0], ids[1]});
    if (t2_glued_to >= 0) glue_side_from_.push_back({ids[1], ids[0]});
    bar.node = node;
    m_.four_bars.push_back(bar);
    if (node >= 0) {
      node_bar_[node] = static_cast<int>(m_.four_bars.size()) - 1;
      node_patches_[node] = ids;
    }
  }

  void build_root(int node) {
    const std::vector<double>& p = tree_.nodes[node].parameters;
    FourBar bar;
    bar.type = tree_.nodes[node].type;
    bar.bodies[0] = 0;
    for (int i = 1; i < 4; ++i) bar.bodies[i] = m_.body_count++;
    if (bar.type == NodeType::PM) {
      const double psi = deg2rad(p[0]), offset = p[1], d2 = p[2], d3 = p[3];
      check_pm_distances(node, d2, d3);
      const Vec2 n(std::cos(psi), std::sin(psi));
      const Vec2 d(n.y(), -n.x());
      const double x[4] = {0.0, d2, d3, d3 - d2};
      for (int k = 0; k < 4; ++k) bar.hinge_lines[k] = Line2{(offset + x[k]) * n, d};
      add_four_bar(bar, node, PatchRole::Mechanism, segments(node, p, 4, false), -1, -1);
    } else {
      const Vec2 apex(p[0], p[1]);
      const double phi1 = deg2rad(p[2]), beta = deg2rad(p[3]), alpha = deg2rad(p[4]);
      check_vm_angles(node, beta, alpha);
      set_vm_lines(bar, apex, Vec2(std::cos(phi1), std::sin(phi1)), beta, alpha);
      add_four_bar(bar, node, PatchRole::Mechanism, segments(node, p, 5, true), -1, -1);
    }
    // Turning about h1 by a positive angle lifts the side its normal points
    // to; T2 must rise off the page, whichever side of h1 it lies on.
    m_.root_bar = 0;
    const Line2& h1 = m_.four_bars[0].hinge_lines[0];
    m_.four_bars[0].lift_sign = h1.signed_distance(centroid(m_.patches[node_patches_[node][1]].polygon)) > 0 ? 1.0 : -1.0;
  }

  static void set_vm_lines(FourBar& bar, const Vec2& apex, const Vec2& u1, double beta, double alpha) {
    const double angles[4] = {0.0, beta, beta + alpha, alpha};
    for (int k = 0; k < 4; ++k) bar.hinge_lines[k] = Line2{apex, rotated(u1, angles[k])};
    bar.alpha = std::abs(alpha);
    bar.beta = std::abs(beta);
    bar.branch = vm_branch(bar.alpha, bar.beta);
  }

  // A PM or VM whose h1 is hinge `parent_hinge` of the four-bar of `parent`
  // (node index, or the root for the pull-tab).
  void build_child(int node, NodeType type, int parent, int parent_hinge, int host, LinkageKind kind,
                   bool reverse, const std::vector<double>& p) {
    const int parent_bar_index = node_bar_[parent];
    const FourBar& parent_bar = m_.four_bars[parent_bar_index];
    const int k = parent_hinge - 1;
    const int first = k + 1, second = (k + 1) % 4 + 1;  // the parent patches at that hinge
    if (host != first && host != second)
      fail(node, "host_patch " + std::to_string(host) + " is not at the parent's hinge h" +
                     std::to_string(parent_hinge) + " (it joins T" + std::to_string(first) + " and T" +
                     std::to_string(second) + ")");
    const int other = host == first ? second : first;
    const bool folded = parent_hinge == 1 || parent_hinge == 3;
    if (kind == LinkageKind::Opposite && folded)
      fail(node, "an opposite hinge linkage sits on a hinge that starts straight (h2 or h4), not h" +
                     std::to_string(parent_hinge));
    if (kind != LinkageKind::Opposite && !folded)
      fail(node, std::string("an ") + to_string(kind) +
                     " hinge linkage sits on a hinge that starts folded (h1 or h3), not h" +
                     std::to_string(parent_hinge));
    const Line2& line = parent_bar.hinge_lines[k];
    const std::array<int, 4>& parent_patches = node_patches_[parent];
    const int host_patch = parent_patches[host - 1];
    const int other_patch = parent_patches[other - 1];
    const double host_side = line.signed_distance(centroid(m_.patches[host_patch].polygon)) > 0 ? 1.0 : -1.0;
    const double side = kind == LinkageKind::Supplemental ? -host_side : host_side;
    const Vec2 n = side * line.normal();

    FourBar bar;
    bar.type = type;
    bar.bodies[0] = m_.patches[host_patch].body;
    bar.bodies[1] = m_.patches[other_patch].body;
    bar.bodies[2] = m_.body_count++;
    bar.bodies[3] = m_.body_count++;
    std::array<std::array<double, 2>, 4> seg{};
    if (type == NodeType::PM) {
      const double d2 = p[0], d3 = p[1];
      check_pm_distances(node, d2, d3);
      const Vec2 d = side > 0 ? line.direction : Vec2(-line.direction);
      const double x[4] = {0.0, d2, d3, d3 - d2};
      for (int i = 0; i < 4; ++i) bar.hinge_lines[i] = Line2{line.point + x[i] * n, d};
      seg = segments(node, p, 2, false);
    } else {
      const Vec2 apex = line.at(p[0]);
      const Vec2 u1 = reverse ? Vec2(-line.direction) : line.direction;
      const Vec2 u1_normal(-u1.y(), u1.x());
      const double turn = u1_normal.dot(n) > 0 ? 1.0 : -1.0;
      const double beta = deg2rad(p[1]), alpha = deg2rad(p[2]);
      if (beta <= 0 || alpha <= 0)
        fail(node, "a V-fold on a hinge linkage takes positive beta and alpha (their turn follows the linkage)");
      check_vm_angles(node, beta, alpha);
      set_vm_lines(bar, apex, u1, turn * beta, turn * alpha);
      seg = segments(node, p, 3, true);
    }
    // The child's h1 must share some of the parent's hinge to be glued there.
    const Hinge& shared = m_.hinges[parent_hinge_id(parent, parent_hinge)];
    const Vec2 c0 = bar.hinge_lines[0].at(seg[0][0]), c1 = bar.hinge_lines[0].at(seg[0][1]);
    const double overlap = interval_overlap(line.position(c0), line.position(c1), line.position(shared.line[0]),
                                            line.position(shared.line[1]));
    if (overlap < options_.min_edge_mm)
      fail(node, "its h1 shares " + fmt(overlap) + " mm of the parent's hinge h" + std::to_string(parent_hinge) +
                     "; it needs at least " + fmt(options_.min_edge_mm) + " mm to be glued there");
    add_four_bar(bar, node, node >= 0 ? PatchRole::Mechanism : PatchRole::Tab, seg, host_patch, other_patch);
  }

  int parent_hinge_id(int node, int index) const {
    for (const Hinge& h : m_.hinges)
      if (h.node == node && h.index == index) return h.id;
    fail(node, "has no hinge h" + std::to_string(index));
  }

  // The host's mechanism hinge lines, for the one-side-of-each-hinge rule
  // (a slide patch's hinge may sit inside it).
  std::vector<Line2> hinge_lines_of(int patch) const {
    std::vector<Line2> lines;
    for (const Hinge& h : m_.hinges) {
      if (h.index == 0 || (h.patches[0] != patch && h.patches[1] != patch)) continue;
      lines.push_back(Line2{h.line[0], (h.line[1] - h.line[0]).normalized()});
    }
    return lines;
  }

  void check_one_side(int node, const Polygon2& polygon, int host_patch, const std::string& what) const {
    const Vec2 host_centre = centroid(m_.patches[host_patch].polygon);
    for (const Line2& line : hinge_lines_of(host_patch)) {
      const double host_side = line.signed_distance(host_centre) > 0 ? 1.0 : -1.0;
      for (const Vec2& v : polygon)
        if (host_side * line.signed_distance(v) < -1e-6)
          fail(node, what + " crosses a hinge line of the patch it is on");
    }
  }

  void build_extended(int node) {
    const LinkageNode& ep = tree_.nodes[node];
    const int host_patch = node_patches_[ep.parent][ep.host_patch - 1];
    Polygon2 polygon;
    for (size_t i = 0; i + 1 < ep.parameters.size(); i += 2)
      polygon.emplace_back(ep.parameters[i], ep.parameters[i + 1]);
    const int id = add_patch(PatchRole::Extended, node, 0, polygon, m_.patches[host_patch].body, host_patch);
    m_.patches[id].glued_side = -1;  // glued behind its host
    // Paper glued onto the ground lies on the page and may reach past its hinges (mechanism.h).
    if (m_.patches[host_patch].role != PatchRole::Ground)
      check_one_side(node, m_.patches[id].polygon, host_patch, "the extended patch");
    const double glue = intersection_area_with_convex(m_.patches[id].polygon, m_.patches[host_patch].polygon);
    if (glue < options_.min_patch_area_mm2)
      fail(node, "the extended patch overlaps its host T" + std::to_string(ep.host_patch) + " by " + fmt(glue) +
                     " mm^2; it must overlap it to be glued on");
  }

  void build_slider(int node) {
    const LinkageNode& sm = tree_.nodes[node];
    const FourBar& bar = m_.four_bars[node_bar_[sm.parent]];
    const std::array<int, 4>& patches = node_patches_[sm.parent];
    const int hinge_patch = patches[sm.host_patch - 1];
    const int slit_patch = patches[sm.slit_patch - 1];
    const std::vector<double>& p = sm.parameters;
    Slider slider;
    slider.node = node;
    slider.bar = node_bar_[sm.parent];
    slider.hinge_body = m_.patches[hinge_patch].body;
    slider.slit_body = m_.patches[slit_patch].body;
    const Line2& h1 = bar.hinge_lines[0];
    if (bar.type == NodeType::PM) {
      const Vec2 n = h1.normal();
      slider.hinge_line = Line2{h1.point + p[0] * n, h1.direction};
      slider.slit_line = Line2{h1.point + p[1] * n, h1.direction};
      if (std::abs(p[1] - p[0]) < options_.min_edge_mm) fail(node, "its slit lies on its hinge line");
      slider.towards_slit = p[1] > p[0] ? n : Vec2(-n);
    } else {
      // Angles turn the way the V-fold's fan turns.
      const double turn = cross(h1.direction, bar.hinge_lines[3].direction) > 0 ? 1.0 : -1.0;
      const Vec2 uh = rotated(h1.direction, turn * deg2rad(p[0]));
      const Vec2 us = rotated(h1.direction, turn * deg2rad(p[1]));
      slider.hinge_line = Line2{h1.point, uh};
      slider.slit_line = Line2{h1.point, us};
      const double across = cross(uh, us);
      if (std::abs(across) < std::sin(deg2rad(1.0)) || uh.dot(us) <= 0)
        fail(node, "its slit ray must be within 1..89 degrees of its hinge ray");
      slider.towards_slit = across > 0 ? Vec2(-uh.y(), uh.x()) : Vec2(uh.y(), -uh.x());
    }
    const double s0 = p[2], s1 = p[3], length = p[4];
    if (s1 - s0 < options_.min_edge_mm) fail(node, "its hinge must end after it starts");
    if (length < options_.min_edge_mm) fail(node, "its slide patch needs a positive length");
    const Vec2 a = slider.hinge_line.at(s0), b = slider.hinge_line.at(s1);
    for (const Vec2& q : {a, b, Vec2(0.5 * (a + b))})
      if (!inside_or_on(m_.patches[hinge_patch].polygon, q, 1e-6))
        fail(node, "its hinge does not lie on its host patch T" + std::to_string(sm.host_patch));
    slider.hinge_start = s0;
    slider.hinge_end = s1;
    slider.length = length;
    slider.body = m_.body_count++;
    const Polygon2 rectangle{a, b, b + length * slider.towards_slit, a + length * slider.towards_slit};
    slider.patch = add_patch(PatchRole::Slide, node, 0, rectangle, slider.body, -1);
    check_working_hinge(node, "the slide patch's hinge", a, b);
    add_hinge(hinge_patch, slider.patch, a, b, node, 0);
    Slit slit;
    slit.patch = slit_patch;
    slit.slide_patch = slider.patch;
    m_.slits.push_back(slit);  // its extent follows from the motion
    m_.sliders.push_back(slider);
  }

  void build_pull_tab() {
    const FourBar& root = m_.four_bars[m_.root_bar];
    const Line2& h4 = root.hinge_lines[3];
    const Hinge root_h4 = m_.hinges[parent_hinge_id(0, 4)];
    const Polygon2 t4 = m_.patches[node_patches_[0][3]].polygon;  // a copy: building the tab adds patches
    const double host_side = h4.signed_distance(centroid(t4)) > 0 ? 1.0 : -1.0;
    const PullTabOptions& o = tree_.pull_tab;
    if (o.throw_mm <= 0 || o.width_mm <= 0 || o.handle_mm < 0)
      fail(-1, "throw and width must be positive and handle at least 0");
    const Vec2 mid = 0.5 * (root_h4.line[0] + root_h4.line[1]);
    const double half = std::min(0.5 * o.width_mm, 0.4 * (root_h4.line[1] - root_h4.line[0]).norm());
    // How far T4 reaches from h4: at its nearest far corner, which for a
    // PM's T4 (between parallel lines) is so all along. A V-fold's T4 is a
    // wedge, and a corner by its apex may leave less than a knife cuts where
    // the tab is not: then T4 is measured at either end of the tab instead
    // (T4 is convex, so least there). Tabs that were wide enough build as
    // they always did, so their design files still read.
    double t4_depth = 1e300;
    for (const Vec2& v : t4)
      if (std::abs(h4.signed_distance(v)) > 1e-9) t4_depth = std::min(t4_depth, host_side * h4.signed_distance(v));
    auto t4_depth_at = [&](double position) {
      const Vec2 from = h4.at(position), normal = host_side * h4.normal();
      double depth = 0.0;
      for (size_t i = 0; i < t4.size(); ++i) {
        const Vec2 p = t4[i] - from, q = t4[(i + 1) % t4.size()] - from;
        const double sp = cross(normal, p), sq = cross(normal, q);  // sides of the normal's line
        if ((sp > 0 && sq > 0) || (sp < 0 && sq < 0)) continue;
        const double f = sp == sq ? 1.0 : sp / (sp - sq);  // equal: both on the line
        depth = std::max({depth, normal.dot(p + f * (q - p)), sp == 0 ? normal.dot(p) : 0.0});
      }
      return depth;
    };
    const double least_width = CraftLimits{}.min_strip_mm;
    if (root.type == NodeType::VM && 0.45 * t4_depth < least_width)
      t4_depth = std::min(t4_depth_at(h4.position(mid) - half), t4_depth_at(h4.position(mid) + half));
    double design_depth = 0.0;
    for (const Patch& patch : m_.patches)
      for (const Vec2& v : patch.polygon) design_depth = std::max(design_depth, host_side * h4.signed_distance(v));
    const double a = std::min(o.throw_mm, 0.45 * t4_depth);
    if (a < least_width)
      fail(-1, "the root's T4 reaches only " + fmt(t4_depth) + " mm from h4 where the pull-tab joins it: the tab's "
               "pieces would be " + fmt(a) + " mm wide, narrower than a knife cuts (" + fmt(least_width) +
               " mm); make T4 wider");
    const double b = design_depth + o.handle_mm;
    // Positions along the tab's own hinge direction, which turns with its side.
    const double direction = host_side > 0 ? 1.0 : -1.0;
    const double centre = direction * h4.position(mid);
    std::vector<double> params{b, a + b};
    for (int k = 0; k < 4; ++k) {
      params.push_back(centre - half);
      params.push_back(centre + half);
    }
    build_child(-1, NodeType::PM, 0, 4, 4, LinkageKind::Opposite, false, params);
    // Its T1 is glued under the root's T4: it must lie on it.
    const Patch& tab_t1 = m_.patches[m_.patches.size() - 4];
    const double on_t4 = intersection_area_with_convex(tab_t1.polygon, t4);
    if (on_t4 < 0.99 * std::abs(signed_area(tab_t1.polygon)))
      fail(-1, "it does not fit under the root's T4 (make T4 wider along h4 or the tab narrower)");
  }

  // A glued patch lies on the face of its host towards which its own
  // mechanism opens, found from the motion just after t = 0.
  void settle_glued_sides() {
    const double t = 1e-3;
    const std::vector<Pose> poses = body_poses(m_, t);
    for (const auto& [patch_id, partner_id] : glue_side_from_) {
      Patch& patch = m_.patches[patch_id];
      const Patch& partner = m_.patches[partner_id];
      const Pose relative = poses[patch.body].inverse() * poses[partner.body];
      const double z = (relative * lift(centroid(partner.polygon))).z();
      patch.glued_side = z >= 0 ? 1 : -1;
    }
  }

  // Constraints that hold over the whole motion: V-folds close and turn
  // from 0 to pi; slide patches never fall out of their slits.
  void check_motion_constraints() {
    const int n = std::max(3, options_.constraint_samples);
    for (const FourBar& bar : m_.four_bars) {
      if (bar.type != NodeType::VM) continue;
      double previous = 0.0;
      for (int i = 1; i < n; ++i) {
        const double theta = kPi * i / (n - 1);
        const double phi = vm_follower_angle(bar.alpha, bar.beta, theta, bar.branch);
        if (phi < previous - 1e-9 || phi > kPi + 1e-9)
          fail(bar.node, "the V-fold does not open monotonically from flat to flat");
        previous = phi;
      }
    }
    std::vector<std::array<double, 2>> extent(m_.sliders.size(), {1e300, -1e300});
    for (int i = 1; i < n - 1; ++i) {
      const double t = static_cast<double>(i) / (n - 1);
      const std::vector<Pose> poses = body_poses(m_, t);
      for (size_t s = 0; s < m_.sliders.size(); ++s) slide_sample(s, poses, extent[s]);
    }
    for (size_t s = 0; s < m_.sliders.size(); ++s) {
      const Slider& slider = m_.sliders[s];
      Slit& slit = m_.slits[s];
      const double lo = extent[s][0] - options_.slit_margin_mm, hi = extent[s][1] + options_.slit_margin_mm;
      slit.line[0] = slider.slit_line.at(lo);
      slit.line[1] = slider.slit_line.at(hi);
      const Patch& host = m_.patches[slit.patch];
      for (const Vec2& q : slit.line)
        if (!inside_or_on(host.polygon, q, 1e-6))
          fail(slider.node, "its slit (" + fmt(hi - lo) + " mm long, as the motion needs) does not fit on T" +
                                std::to_string(host.index));
    }
  }

  // At one state: the slit line must cross the slide patch from side to
  // side, with its hinge on one side and its far edge on the other.
  void slide_sample(size_t s, const std::vector<Pose>& poses, std::array<double, 2>& extent) {
    const Slider& slider = m_.sliders[s];
    const Pose to_slide = poses[slider.body].inverse() * poses[slider.slit_body];
    const Vec3 a = to_slide * lift(slider.slit_line.at(0.0));
    const Vec3 b = to_slide * lift(slider.slit_line.at(1.0));
    const Line2& hl = slider.hinge_line;
    const double length = slider.length;
    auto local = [&](const Vec3& q) {
      const Vec2 q2(q.x(), q.y());
      return Vec2(hl.position(q2), slider.towards_slit.dot(q2 - hl.point));
    };
    const Vec2 la = local(a), lb = local(b);
    if (std::abs(lb.x() - la.x()) < 1e-12) fail(slider.node, "its slit turned across its slide patch");
    for (double x : {slider.hinge_start, slider.hinge_end}) {
      const double f = (x - la.x()) / (lb.x() - la.x());
      const double y = la.y() + f * (lb.y() - la.y());
      if (y < options_.min_edge_mm || y > length - options_.min_edge_mm)
        fail(slider.node, "the slide patch (length " + fmt(length) +
                              " mm) does not stay through its slit over the whole motion: the slit is " + fmt(y) +
                              " mm from the hinge at some state");
      // Where the slide patch crosses the slit, as a position along the slit line.
      const Vec3 crossing = a + f * (b - a);
      const Vec3 in_slit_frame = to_slide.inverse() * crossing;
      const double position = slider.slit_line.position(Vec2(in_slit_frame.x(), in_slit_frame.y()));
      extent[0] = std::min(extent[0], position);
      extent[1] = std::max(extent[1], position);
    }
  }
};

}  // namespace

Mechanism build_mechanism(const LinkageTree& tree, const BuildOptions& options) {
  return Builder(tree, options).build();
}

std::vector<Pose> body_poses(const Mechanism& mechanism, double t) {
  std::vector<Pose> poses(static_cast<size_t>(mechanism.body_count), Pose::Identity());
  for (size_t i = 0; i < mechanism.four_bars.size(); ++i) {
    const FourBar& bar = mechanism.four_bars[i];
    const Pose& base = poses[bar.bodies[0]];
    Pose input;
    if (static_cast<int>(i) == mechanism.root_bar) {
      const Line2& h1 = bar.hinge_lines[0];
      input = rotation_about(lift(h1.point), lift(h1.direction), bar.lift_sign * drive_angle(t));
      poses[bar.bodies[1]] = base * input;
    } else {
      input = base.inverse() * poses[bar.bodies[1]];
    }
    const FourBarPoses loop = solve_four_bar(bar, input);
    poses[bar.bodies[2]] = base * loop.coupler;
    poses[bar.bodies[3]] = base * loop.follower;
  }
  for (const Slider& slider : mechanism.sliders) {
    const Pose& hinge_pose = poses[slider.hinge_body];
    const Pose slit_in_hinge = hinge_pose.inverse() * poses[slider.slit_body];
    const Vec3 axis = lift(slider.hinge_line.direction);
    const Vec3 origin = lift(slider.hinge_line.point);
    // The slide patch's plane holds its hinge line and the slit line; take
    // the slit point farthest from the hinge axis (for a VM the apex is on it).
    Vec3 best = Vec3::Zero();
    for (double s : {0.0, 1.0}) {
      const Vec3 q = slit_in_hinge * lift(slider.slit_line.at(s)) - origin;
      const Vec3 across = q - q.dot(axis) * axis;
      if (across.norm() > best.norm()) best = across;
    }
    const Vec3 start = lift(slider.towards_slit);
    const double omega = std::atan2(axis.dot(start.cross(best)), start.dot(best));
    poses[slider.body] = hinge_pose * rotation_about(origin, axis, omega);
  }
  return poses;
}

std::vector<Pose> patch_poses(const Mechanism& mechanism, double t) {
  const std::vector<Pose> bodies = body_poses(mechanism, t);
  std::vector<Pose> poses;
  poses.reserve(mechanism.patches.size());
  for (const Patch& patch : mechanism.patches) poses.push_back(bodies[patch.body]);
  return poses;
}

double picture_area(const Mechanism& mechanism) {
  double total = 0.0;
  for (const Patch& p : mechanism.patches)
    if (is_picture(p)) total += std::abs(signed_area(p.polygon));
  return total;
}

}  // namespace popup
