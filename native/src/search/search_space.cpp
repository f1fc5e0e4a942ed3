#include "popup/search_space.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>

#include "popup/error.h"

namespace popup {

int gene_count(const NodeSpec& spec) {
  LinkageNode node;
  node.type = spec.type;
  node.linkage = spec.linkage;
  node.parameters.assign(static_cast<size_t>(2 * spec.ep_vertices), 0.0);
  return LinkageTree::parameter_count(node);
}

int Configuration::gene_count() const {
  int n = 0;
  for (const NodeSpec& spec : nodes) n += popup::gene_count(spec);
  return n;
}

int Configuration::mechanism_count() const {
  int n = 0;
  for (const NodeSpec& spec : nodes) n += spec.type != NodeType::EP;
  return n;
}

int Configuration::extended_count() const { return static_cast<int>(nodes.size()) - mechanism_count(); }

std::vector<int> Configuration::gene_offsets() const {
  std::vector<int> offsets;
  int k = 0;
  for (const NodeSpec& spec : nodes) {
    offsets.push_back(k);
    k += popup::gene_count(spec);
  }
  return offsets;
}

std::string Configuration::describe() const {
  std::ostringstream out;
  for (size_t i = 0; i < nodes.size(); ++i) {
    const NodeSpec& s = nodes[i];
    if (i) out << " | ";
    out << to_string(s.type);
    if (s.parent < 0) continue;
    out << "@" << s.parent;
    if (s.type == NodeType::EP) out << "T" << s.host_patch << "x" << s.ep_vertices;
    else if (s.type == NodeType::SM) out << "T" << s.host_patch << "T" << s.slit_patch;
    else out << "h" << s.parent_hinge << to_string(s.linkage) << "T" << s.host_patch << (s.reverse ? "r" : "");
  }
  return out.str();
}

std::string Configuration::key() const {
  return placement == 0 ? describe() : describe() + " #" + std::to_string(placement);
}

namespace {

// Two genes to an interval inside [lo, hi]: each places one end.
std::pair<double, double> interval(double g0, double g1, double lo, double hi) {
  const double a = lo + g0 * (hi - lo), b = lo + g1 * (hi - lo);
  return {std::min(a, b), std::max(a, b)};
}

const FourBar& bar_of(const Mechanism& m, int node) {
  for (const FourBar& bar : m.four_bars)
    if (bar.node == node) return bar;
  throw Error("decoding: node " + std::to_string(node) + " is not a mechanism");
}

const Hinge& hinge_of(const Mechanism& m, int node, int index) {
  for (const Hinge& h : m.hinges)
    if (h.node == node && h.index == index) return h;
  throw Error("decoding: node " + std::to_string(node) + " has no hinge h" + std::to_string(index));
}

const Patch& patch_of(const Mechanism& m, int node, int index) {
  for (const Patch& p : m.patches)
    if (p.node == node && p.index == index) return p;
  throw Error("decoding: node " + std::to_string(node) + " has no patch T" + std::to_string(index));
}

constexpr int kPatchHinges[4][2] = {{1, 4}, {1, 2}, {2, 3}, {3, 4}};

void push_segments(std::vector<double>& p, const double* g, double lo, double hi) {
  for (int k = 0; k < 4; ++k) {
    const auto [a, b] = interval(g[2 * k], g[2 * k + 1], lo, hi);
    p.push_back(a);
    p.push_back(b);
  }
}

// Roots are placed so that both flat states sit around the page centre: a
// PM covers [0, a + b] across its first hinge at t = 0 and [-b, a] at
// t = 1, so its line goes a/2 before the centre it is given.
std::vector<double> decode_root(const NodeSpec& spec, const double* g, double size) {
  std::vector<double> p;
  if (spec.type == NodeType::PM) {
    const double d2 = 2.0 + g[2] * 0.5 * size, d3 = d2 + 2.0 + g[3] * 0.5 * size;
    const double centre = size * (0.6 * g[1] - 0.3);
    p = {360.0 * g[0], centre - 0.5 * (d3 - d2), d2, d3};
    push_segments(p, g + 4, -0.5 * size, 0.5 * size);
  } else {
    double beta = 90.0 * (2.0 * g[3] - 1.0);
    if (std::abs(beta) < 3.0) beta = beta < 0 ? -3.0 : 3.0;
    const double alpha_max = std::min(120.0, 170.0 - std::abs(beta));
    const double alpha = (beta < 0 ? -1.0 : 1.0) * (3.0 + g[4] * (alpha_max - 3.0));
    p = {size * (g[0] - 0.5), size * (g[1] - 0.5), 360.0 * g[2], beta, alpha};
    push_segments(p, g + 5, 0.0, 0.75 * size);
  }
  return p;
}

std::vector<double> decode_hinge_child(const NodeSpec& spec, const double* g, double size, const Mechanism& layout) {
  const FourBar& parent = bar_of(layout, spec.parent);
  const Line2& line = parent.hinge_lines[spec.parent_hinge - 1];
  const Hinge& shared = hinge_of(layout, spec.parent, spec.parent_hinge);
  std::vector<double> p;
  if (spec.type == NodeType::PM) {
    // The same side rule as the builder: positions run along the child's h1.
    const Patch& host = patch_of(layout, spec.parent, spec.host_patch);
    const double host_side = line.signed_distance(centroid(host.polygon)) > 0 ? 1.0 : -1.0;
    const double side = spec.linkage == LinkageKind::Supplemental ? -host_side : host_side;
    const Vec2 d = side > 0 ? line.direction : Vec2(-line.direction);
    const double q0 = d.dot(shared.line[0] - line.point), q1 = d.dot(shared.line[1] - line.point);
    const double lo = std::min(q0, q1), hi = std::max(q0, q1);
    p = {2.0 + g[0] * 0.5 * size, 0.0};
    p[1] = p[0] + 2.0 + g[1] * 0.5 * size;
    const auto [a, b] = interval(g[2], g[3], lo, hi);
    p.push_back(a);
    p.push_back(b);
    for (int k = 1; k < 4; ++k) {
      const auto [c, e] = interval(g[2 + 2 * k], g[3 + 2 * k], lo - 0.5 * size, hi + 0.5 * size);
      p.push_back(c);
      p.push_back(e);
    }
  } else {
    const double q0 = line.direction.dot(shared.line[0] - line.point);
    const double q1 = line.direction.dot(shared.line[1] - line.point);
    const double lo = std::min(q0, q1), hi = std::max(q0, q1);
    // The apex lies before the shared segment along the child's h1 ray.
    const double apex = spec.reverse ? hi + g[0] * size : lo - g[0] * size;
    const double r_lo = spec.reverse ? apex - hi : lo - apex, r_hi = spec.reverse ? apex - lo : hi - apex;
    const double beta = 3.0 + g[1] * 57.0;
    const double alpha = 3.0 + g[2] * (std::min(120.0, 170.0 - beta) - 3.0);
    p = {apex, beta, alpha};
    const auto [a, b] = interval(g[3], g[4], r_lo, r_hi);
    p.push_back(a);
    p.push_back(b);
    for (int k = 1; k < 4; ++k) {
      const auto [c, e] = interval(g[3 + 2 * k], g[4 + 2 * k], 0.0, r_hi + 0.5 * size);
      p.push_back(c);
      p.push_back(e);
    }
  }
  return p;
}

// A patch's extent along a line, as positions from the line's point.
std::pair<double, double> extent_along(const Polygon2& polygon, const Line2& line) {
  double lo = 1e300, hi = -1e300;
  for (const Vec2& v : polygon) {
    lo = std::min(lo, line.position(v));
    hi = std::max(hi, line.position(v));
  }
  return {lo, hi};
}

std::vector<double> decode_slide(const NodeSpec& spec, const double* g, double size, const Mechanism& layout) {
  const FourBar& bar = bar_of(layout, spec.parent);
  const Line2& h1 = bar.hinge_lines[0];
  // Each patch's span across the hinges: distances from h1 (PM) or angles
  // from h1 (VM, degrees, the way the fan turns).
  double at[4];
  if (bar.type == NodeType::PM) {
    for (int k = 0; k < 4; ++k) at[k] = h1.signed_distance(bar.hinge_lines[k].point);
  } else {
    const double a = rad2deg(bar.alpha), b = rad2deg(bar.beta);
    at[0] = 0.0, at[1] = b, at[2] = a + b, at[3] = a;
  }
  auto span = [&](int patch) {
    const double x = at[kPatchHinges[patch - 1][0] - 1], y = at[kPatchHinges[patch - 1][1] - 1];
    return std::pair{std::min(x, y), std::max(x, y)};
  };
  const auto [h_lo, h_hi] = span(spec.host_patch);
  const auto [s_lo, s_hi] = span(spec.slit_patch);
  const double hinge = h_lo + (0.05 + 0.9 * g[0]) * (h_hi - h_lo);
  const double slit = s_lo + (0.05 + 0.9 * g[1]) * (s_hi - s_lo);
  Line2 hinge_line;
  if (bar.type == NodeType::PM) {
    hinge_line = Line2{h1.point + hinge * h1.normal(), h1.direction};
  } else {
    const double turn = cross(h1.direction, bar.hinge_lines[3].direction) > 0 ? 1.0 : -1.0;
    const double c = std::cos(turn * deg2rad(hinge)), s = std::sin(turn * deg2rad(hinge));
    hinge_line = Line2{h1.point, Vec2(c * h1.direction.x() - s * h1.direction.y(), s * h1.direction.x() + c * h1.direction.y())};
  }
  const auto [lo, hi] = extent_along(patch_of(layout, spec.parent, spec.host_patch).polygon, hinge_line);
  const auto [a, b] = interval(g[2], g[3], lo, hi);
  return {hinge, slit, a, b, 2.0 + g[4] * size};
}

// An EP as a star around the middle of its host, in the host's bilinear
// coordinates (u along its hinges, v across from the first to the second):
// it can reach past the host's ends but never across its hinge lines, nor,
// on a V-fold, past the apex (where the hinge rays end). On the ground it
// lies on the page: a star around the ground's middle, axes along and
// across its first hinge, radius in millimetres up to the space's
// ground_reach. Vertex k lies at angle 2 pi (k + 0.8 (g[2k] - 0.5)) / n and
// radius 0.15 + 0.85 g[2k + 1].
class ExtendedFrame {
 public:
  ExtendedFrame(const NodeSpec& spec, const Mechanism& layout, const SearchSpace& space)
      : a_(hinge_of(layout, spec.parent, kPatchHinges[spec.host_patch - 1][0])),
        b_(hinge_of(layout, spec.parent, kPatchHinges[spec.host_patch - 1][1])) {
    const FourBar& bar = bar_of(layout, spec.parent);
    const Patch& host = patch_of(layout, spec.parent, spec.host_patch);
    if (host.role == PatchRole::Ground && space.ground_reach > 0) {
      on_page_ = true;
      centre_ = centroid(host.polygon);
      along_ = (a_.line[1] - a_.line[0]).normalized();
      reach_mm_ = space.ground_reach * space.size_mm;
      return;
    }
    if (bar.type == NodeType::VM) {
      const Vec2& apex = bar.hinge_lines[0].point;
      for (const Hinge* h : {&a_, &b_})
        u_min_ = std::max(u_min_, -(h->line[0] - apex).norm() / (h->line[1] - h->line[0]).norm() + 0.02);
    }
  }

  static constexpr double kMinRadius = 0.15;

  Vec2 at(double angle, double radius) const {
    if (on_page_)
      return centre_ + radius * reach_mm_ * (std::cos(angle) * along_ + std::sin(angle) * Vec2(-along_.y(), along_.x()));
    const double u = std::max(u_min_, 0.5 + radius * std::cos(angle));
    const double v = std::clamp(0.5 + 0.5 * radius * std::sin(angle), 0.02, 0.98);
    const Vec2 pa = a_.line[0] + u * (a_.line[1] - a_.line[0]);
    const Vec2 pb = b_.line[0] + u * (b_.line[1] - b_.line[0]);
    return (1.0 - v) * pa + v * pb;
  }

 private:
  const Hinge& a_;
  const Hinge& b_;
  double u_min_ = -0.5;
  bool on_page_ = false;
  Vec2 centre_ = Vec2::Zero(), along_ = Vec2::UnitX();
  double reach_mm_ = 0.0;
};

std::vector<double> decode_extended(const NodeSpec& spec, const double* g, const Mechanism& layout,
                                    const SearchSpace& space) {
  const ExtendedFrame frame(spec, layout, space);
  std::vector<double> p;
  const int n = spec.ep_vertices;
  for (int k = 0; k < n; ++k) {
    const double angle = 2.0 * kPi * (k + 0.8 * (g[2 * k] - 0.5)) / n;
    const Vec2 q = frame.at(angle, ExtendedFrame::kMinRadius + (1.0 - ExtendedFrame::kMinRadius) * g[2 * k + 1]);
    p.push_back(q.x());
    p.push_back(q.y());
  }
  return p;
}

}  // namespace

LinkageTree decode(const Configuration& c, const std::vector<double>& genes, const SearchSpace& space) {
  if (static_cast<int>(genes.size()) != c.gene_count())
    throw Error("decoding: " + std::to_string(genes.size()) + " genes for a configuration of " +
                std::to_string(c.gene_count()));
  LinkageTree tree;
  tree.pull_tab = space.pull_tab;
  LinkageTree prefix;
  prefix.pull_tab.enabled = false;
  BuildOptions layout_only;
  layout_only.check_motion = false;
  Mechanism layout;
  int offset = 0;
  for (size_t i = 0; i < c.nodes.size(); ++i) {
    const NodeSpec& spec = c.nodes[i];
    const double* g = genes.data() + offset;
    offset += gene_count(spec);
    // Children look at the layout of everything before them.
    if (spec.parent >= 0) layout = build_mechanism(prefix, layout_only);
    LinkageNode node;
    node.id = static_cast<int>(i);
    node.type = spec.type;
    node.parent = spec.parent;
    node.linkage = spec.linkage;
    node.parent_hinge = spec.parent_hinge;
    node.host_patch = spec.host_patch;
    node.slit_patch = spec.slit_patch;
    node.reverse = spec.reverse;
    switch (spec.type) {
      case NodeType::PM:
      case NodeType::VM:
        node.parameters = spec.parent < 0 ? decode_root(spec, g, space.size_mm)
                                          : decode_hinge_child(spec, g, space.size_mm, layout);
        break;
      case NodeType::SM: node.parameters = decode_slide(spec, g, space.size_mm, layout); break;
      case NodeType::EP: node.parameters = decode_extended(spec, g, layout, space); break;
    }
    prefix.nodes.push_back(node);
    tree.nodes.push_back(std::move(node));
  }
  return tree;
}

std::vector<double> aimed_extended_genes(const NodeSpec& spec, const Mechanism& layout, const SearchSpace& space,
                                         const std::function<double(const Vec2&)>& gain) {
  const ExtendedFrame frame(spec, layout, space);
  constexpr int kSteps = 24;
  const double min_radius = ExtendedFrame::kMinRadius, step = (1.0 - min_radius) / kSteps;
  std::vector<double> genes;
  for (int k = 0; k < spec.ep_vertices; ++k) {
    const double angle = 2.0 * kPi * k / spec.ep_vertices;
    // The star's sector widens outwards: a point's share grows with its radius.
    double sum = 0.0, best_sum = 0.0, best = min_radius;
    for (int i = 1; i <= kSteps; ++i) {
      const double radius = min_radius + i * step;
      sum += radius * gain(frame.at(angle, radius - 0.5 * step));
      if (sum > best_sum) best_sum = sum, best = radius;
    }
    genes.push_back(0.5);
    genes.push_back((best - min_radius) / (1.0 - min_radius));
  }
  return genes;
}

std::vector<Configuration> expansions(const Configuration& c, int max_mechanisms, int max_extended, int ep_vertices) {
  std::vector<Configuration> out;
  auto with = [&](const NodeSpec& spec) {
    Configuration next = c;
    next.nodes.push_back(spec);
    out.push_back(std::move(next));
  };
  for (size_t i = 0; i < c.nodes.size(); ++i) {
    const NodeSpec& parent = c.nodes[i];
    if (parent.type != NodeType::PM && parent.type != NodeType::VM) continue;
    const int p = static_cast<int>(i);
    if (c.extended_count() < max_extended)
      for (int patch = 1; patch <= 4; ++patch)
        with(NodeSpec{NodeType::EP, p, LinkageKind::Extended, 0, patch, 0, false, ep_vertices});
    if (c.mechanism_count() >= max_mechanisms) continue;
    for (int hinge = 1; hinge <= 4; ++hinge) {
      const bool folded = hinge == 1 || hinge == 3;
      const int hosts[2] = {hinge, hinge % 4 + 1};
      for (NodeType type : {NodeType::PM, NodeType::VM})
        for (LinkageKind kind : folded ? std::vector<LinkageKind>{LinkageKind::Inner, LinkageKind::Supplemental}
                                       : std::vector<LinkageKind>{LinkageKind::Opposite})
          // Inner and supplemental linkages look the same from either patch.
          for (int h = 0; h < (folded ? 1 : 2); ++h)
            for (bool reverse : type == NodeType::VM ? std::vector<bool>{false, true} : std::vector<bool>{false})
              with(NodeSpec{type, p, kind, hinge, hosts[h], 0, reverse, 0});
    }
    for (int host = 1; host <= 4; ++host)
      for (int slit = 1; slit <= 4; ++slit)
        if (slit != host) with(NodeSpec{NodeType::SM, p, LinkageKind::Slide, 0, host, slit, false, 0});
  }
  return out;
}

}  // namespace popup
