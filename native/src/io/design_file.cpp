#include "popup/design_file.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "popup/error.h"
#include "popup/pattern.h"
#include "popup/output_file.h"

namespace popup {

using nlohmann::json;

void simulate(Design& design, const MotionOptions& options) {
  design.mechanism = build_mechanism(design.tree);
  apply_outlines(design.mechanism, design.outlines);
  design.motion = sample_motion(design.mechanism, options);
}

namespace {

json point(const Vec2& p) { return json::array({p.x(), p.y()}); }

json node_to_json(const LinkageNode& node) {
  json j{{"id", node.id},
         {"type", to_string(node.type)},
         {"parent", node.parent < 0 ? json(nullptr) : json(node.parent)},
         {"linkage", to_string(node.linkage)},
         {"parameters", node.parameters}};
  if (node.is_hinge_linked()) j["parent_hinge"] = node.parent_hinge;
  if (node.linkage != LinkageKind::Root) j["host_patch"] = node.host_patch;
  if (node.type == NodeType::SM) j["slit_patch"] = node.slit_patch;
  if (node.type == NodeType::VM && node.linkage != LinkageKind::Root) j["reverse"] = node.reverse;
  return j;
}

// Reading with the place in the file in every message.
class Reader {
 public:
  explicit Reader(std::string origin) : origin_(std::move(origin)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw Error(origin_ + ": " + where + ": " + what);
  }
  const json& member(const json& object, const std::string& where, const char* key) const {
    if (!object.is_object()) fail(where, "expected an object");
    auto it = object.find(key);
    if (it == object.end()) fail(where, std::string("missing \"") + key + "\"");
    return *it;
  }
  double number(const json& j, const std::string& where) const {
    if (!j.is_number()) fail(where, "expected a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(where, "expected a finite number");
    return v;
  }
  // A number within [lo, hi]; `unit` follows the bounds in the message.
  double number(const json& j, const std::string& where, double lo, double hi, const char* unit = "") const {
    const double v = number(j, where);
    if (!(v >= lo && v <= hi)) fail(where, "must be from " + text_of(lo) + " to " + text_of(hi) + unit + ", not " + text_of(v));
    return v;
  }
  // A coordinate, length or angle of the design.
  double coordinate(const json& j, const std::string& where) const {
    return number(j, where, -kMaxDesignCoordinateMm, kMaxDesignCoordinateMm, " (mm or degrees)");
  }
  // A whole number within [lo, hi], read without wrapping.
  int integer(const json& j, const std::string& where, long long lo, long long hi) const {
    if (!j.is_number_integer()) fail(where, "expected a whole number");
    const bool above = j.is_number_unsigned() && j.get<std::uint64_t>() > static_cast<std::uint64_t>(hi);
    if (above || j.get<long long>() < lo || j.get<long long>() > hi)
      fail(where, "must be from " + std::to_string(lo) + " to " + std::to_string(hi) + ", not " + j.dump());
    return static_cast<int>(j.get<long long>());
  }
  std::string text(const json& j, const std::string& where) const {
    if (!j.is_string()) fail(where, "expected a string");
    return j.get<std::string>();
  }
  const json& array(const json& j, const std::string& where) const {
    if (!j.is_array()) fail(where, "expected an array");
    return j;
  }
  Vec2 vec2(const json& j, const std::string& where) const {
    if (!j.is_array() || j.size() != 2) fail(where, "expected a point [x, y]");
    return {coordinate(j[0], where + "[0]"), coordinate(j[1], where + "[1]")};
  }
  const std::string& origin() const { return origin_; }

 private:
  static std::string text_of(double v) {
    std::ostringstream out;
    out << v;
    return out.str();
  }
  std::string origin_;
};

std::string at(const std::string& base, size_t i) { return base + "[" + std::to_string(i) + "]"; }

LinkageTree read_tree(const Reader& r, const json& j, const std::string& base = "linkage_tree") {
  LinkageTree tree;
  const json& nodes = r.array(r.member(j, base, "nodes"), base + ".nodes");
  // Beyond what solve designs the mechanism and its checks grow without use.
  constexpr size_t kMaxNodes = kMaxTreeMechanisms + kMaxTreeExtendedPatches;
  if (nodes.size() > kMaxNodes)
    r.fail(base + ".nodes", "holds " + std::to_string(nodes.size()) + " nodes; a design has at most " +
                                     std::to_string(kMaxNodes) + " (" + std::to_string(kMaxTreeMechanisms) +
                                     " mechanisms and " + std::to_string(kMaxTreeExtendedPatches) + " extended patches)");
  for (size_t i = 0; i < nodes.size(); ++i) {
    const std::string where = at(base + ".nodes", i);
    const json& n = nodes[i];
    LinkageNode node;
    node.id = r.integer(r.member(n, where, "id"), where + ".id", 0, static_cast<long long>(kMaxNodes));
    if (node.id != static_cast<int>(i)) r.fail(where + ".id", "node ids must be 0, 1, 2, ... in order");
    try {
      node.type = node_type_from_string(r.text(r.member(n, where, "type"), where + ".type"));
      node.linkage = linkage_kind_from_string(r.text(r.member(n, where, "linkage"), where + ".linkage"));
    } catch (const Error& e) {
      if (std::string(e.what()).rfind(r.origin(), 0) == 0) throw;
      r.fail(where, e.what());
    }
    const json& parent = r.member(n, where, "parent");
    if (!parent.is_null() && i == 0) r.fail(where + ".parent", "the root (the first node) has no parent: null");
    node.parent = parent.is_null() ? -1 : r.integer(parent, where + ".parent", 0, static_cast<long long>(i) - 1);
    if (n.contains("parent_hinge")) node.parent_hinge = r.integer(n["parent_hinge"], where + ".parent_hinge", 1, 4);
    if (n.contains("host_patch")) node.host_patch = r.integer(n["host_patch"], where + ".host_patch", 1, 4);
    if (n.contains("slit_patch")) node.slit_patch = r.integer(n["slit_patch"], where + ".slit_patch", 1, 4);
    if (n.contains("reverse")) {
      if (!n["reverse"].is_boolean()) r.fail(where + ".reverse", "expected true or false");
      node.reverse = n["reverse"].get<bool>();
    }
    const json& params = r.array(r.member(n, where, "parameters"), where + ".parameters");
    if (params.size() > 13) r.fail(where + ".parameters", "holds " + std::to_string(params.size()) + " numbers; a node has at most 13");
    for (size_t k = 0; k < params.size(); ++k) node.parameters.push_back(r.coordinate(params[k], at(where + ".parameters", k)));
    tree.nodes.push_back(std::move(node));
  }
  if (tree.mechanism_count() > kMaxTreeMechanisms || tree.extended_patch_count() > kMaxTreeExtendedPatches)
    r.fail(base + ".nodes", "holds " + std::to_string(tree.mechanism_count()) + " mechanisms and " +
                                     std::to_string(tree.extended_patch_count()) + " extended patches; at most " +
                                     std::to_string(kMaxTreeMechanisms) + " and " +
                                     std::to_string(kMaxTreeExtendedPatches));
  if (j.contains("pull_tab")) {
    const json& t = j["pull_tab"];
    const std::string where = base + ".pull_tab";
    if (!t.is_object()) r.fail(where, "expected an object");
    if (t.contains("enabled")) {
      if (!t["enabled"].is_boolean()) r.fail(where + ".enabled", "expected true or false");
      tree.pull_tab.enabled = t["enabled"].get<bool>();
    }
    if (t.contains("throw")) tree.pull_tab.throw_mm = r.number(t["throw"], where + ".throw", 1.0, kMaxPageMm, " mm");
    if (t.contains("width")) tree.pull_tab.width_mm = r.number(t["width"], where + ".width", 1.0, kMaxPageMm, " mm");
    if (t.contains("handle")) tree.pull_tab.handle_mm = r.number(t["handle"], where + ".handle", 1.0, kMaxPageMm, " mm");
  }
  return tree;
}

void check_patches(const Reader& r, const json& patches, const Mechanism& m) {
  r.array(patches, "patches");
  if (patches.size() != m.patches.size())
    r.fail("patches", "holds " + std::to_string(patches.size()) + " patches; the linkage tree builds " +
                          std::to_string(m.patches.size()) + " (run popup-book simulate to recompute)");
  for (size_t i = 0; i < patches.size(); ++i) {
    const std::string where = at("patches", i);
    const Patch& built = m.patches[i];
    if (r.integer(r.member(patches[i], where, "id"), where + ".id", 0, static_cast<long long>(patches.size()) - 1) != built.id)
      r.fail(where + ".id", "patch ids must be 0, 1, 2, ... in order");
    PatchRole role;
    try {
      role = patch_role_from_string(r.text(r.member(patches[i], where, "role"), where + ".role"));
    } catch (const Error& e) {
      r.fail(where + ".role", e.what());
    }
    if (role != built.role) r.fail(where + ".role", std::string("is not what the linkage tree builds (") + to_string(built.role) + ")");
    const json& polygon = r.array(r.member(patches[i], where, "polygon"), where + ".polygon");
    if (polygon.size() != built.polygon.size())
      r.fail(where + ".polygon", "has " + std::to_string(polygon.size()) + " vertices; the linkage tree builds " +
                                     std::to_string(built.polygon.size()));
    for (size_t k = 0; k < polygon.size(); ++k) {
      const Vec2 v = r.vec2(polygon[k], at(where + ".polygon", k));
      if ((v - built.polygon[k]).norm() > 1e-6)
        r.fail(at(where + ".polygon", k), "does not match the linkage tree's parameters (run popup-book simulate)");
    }
  }
}

void check_joints(const Reader& r, const json& j, const Mechanism& m) {
  if (j.contains("hinges")) {
    const json& hinges = r.array(j["hinges"], "hinges");
    if (hinges.size() != m.hinges.size())
      r.fail("hinges", "holds " + std::to_string(hinges.size()) + " hinges; the linkage tree builds " +
                           std::to_string(m.hinges.size()));
    for (size_t i = 0; i < hinges.size(); ++i) {
      const std::string where = at("hinges", i);
      const json& pair = r.array(r.member(hinges[i], where, "patches"), where + ".patches");
      const long long last = static_cast<long long>(m.patches.size()) - 1;
      if (pair.size() != 2 || r.integer(pair[0], where + ".patches[0]", 0, last) != m.hinges[i].patches[0] ||
          r.integer(pair[1], where + ".patches[1]", 0, last) != m.hinges[i].patches[1])
        r.fail(where + ".patches", "does not match the linkage tree");
      const json& line = r.array(r.member(hinges[i], where, "line"), where + ".line");
      if (line.size() != 2) r.fail(where + ".line", "expected two points");
      for (size_t k = 0; k < 2; ++k)
        if ((r.vec2(line[k], at(where + ".line", k)) - m.hinges[i].line[k]).norm() > 1e-6)
          r.fail(at(where + ".line", k), "does not match the linkage tree");
    }
  }
  if (j.contains("slits")) {
    const json& slits = r.array(j["slits"], "slits");
    if (slits.size() != m.slits.size())
      r.fail("slits", "holds " + std::to_string(slits.size()) + " slits; the linkage tree builds " +
                          std::to_string(m.slits.size()));
    for (size_t i = 0; i < slits.size(); ++i) {
      const std::string where = at("slits", i);
      const long long last = static_cast<long long>(m.patches.size()) - 1;
      if (r.integer(r.member(slits[i], where, "patch"), where + ".patch", 0, last) != m.slits[i].patch ||
          r.integer(r.member(slits[i], where, "slide_patch"), where + ".slide_patch", 0, last) != m.slits[i].slide_patch)
        r.fail(where, "does not match the linkage tree");
      const json& line = r.array(r.member(slits[i], where, "line"), where + ".line");
      if (line.size() != 2) r.fail(where + ".line", "expected two points");
      for (size_t k = 0; k < 2; ++k)
        if ((r.vec2(line[k], at(where + ".line", k)) - m.slits[i].line[k]).norm() > 1e-6)
          r.fail(at(where + ".line", k), "does not match the linkage tree");
    }
  }
}

Motion read_motion(const Reader& r, const json& j, const Mechanism& mechanism) {
  const size_t patch_count = mechanism.patches.size();
  Motion motion;
  const json& ts = r.array(r.member(j, "motion", "t"), "motion.t");
  const json& poses = r.array(r.member(j, "motion", "poses"), "motion.poses");
  if (ts.size() < 64) r.fail("motion.t", "needs at least 64 samples, has " + std::to_string(ts.size()));
  if (poses.size() != ts.size())
    r.fail("motion.poses", "has " + std::to_string(poses.size()) + " entries for " + std::to_string(ts.size()) + " values of t");
  for (size_t s = 0; s < ts.size(); ++s) {
    const double t = r.number(ts[s], at("motion.t", s), 0.0, 1.0);
    if ((s == 0 && t != 0.0) || (s + 1 == ts.size() && t != 1.0) || (s > 0 && t <= motion.t.back()))
      r.fail(at("motion.t", s), "t must increase from exactly 0 to exactly 1");
    motion.t.push_back(t);
    const std::string where = at("motion.poses", s);
    const json& row = r.array(poses[s], where);
    if (row.size() != patch_count)
      r.fail(where, "has " + std::to_string(row.size()) + " poses for " + std::to_string(patch_count) + " patches");
    std::vector<Pose> posed;
    for (size_t p = 0; p < row.size(); ++p) {
      const std::string pw = at(where, p);
      const json& m = r.array(row[p], pw);
      if (m.size() != 16) r.fail(pw, "expected the 16 numbers of a row-major 4x4 transform");
      Eigen::Matrix4d matrix;
      for (int k = 0; k < 16; ++k) matrix(k / 4, k % 4) = r.number(m[k], at(pw, k));
      const Eigen::Matrix3d rot = matrix.topLeftCorner<3, 3>();
      if ((rot.transpose() * rot - Eigen::Matrix3d::Identity()).norm() > 1e-6 || rot.determinant() < 0 ||
          (matrix.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
        r.fail(pw, "is not a rigid transform");
      Pose pose = Pose::Identity();
      pose.matrix() = matrix;
      posed.push_back(pose);
    }
    // A stored motion must be the tree's own: the add-on bakes it as it is.
    const std::vector<Pose> expected = patch_poses(mechanism, t);
    for (size_t p = 0; p < posed.size(); ++p)
      if ((posed[p].matrix() - expected[p].matrix()).cwiseAbs().maxCoeff() > 1e-6)
        r.fail(at(where, p), "is not the pose the linkage tree gives at t = " + std::to_string(t) +
                                 " (run popup-book simulate)");
    motion.poses.push_back(std::move(posed));
  }
  return motion;
}

}  // namespace

json energy_to_json(const EnergyTerms& e) {
  return {{"E", e.E},
          {"Ec", e.Ec},
          {"Ea", e.Ea},
          {"Ef", e.Ef},
          {"collision_free", e.collision_free},
          {"redundant", {e.redundant[0], e.redundant[1]}},
          {"unrepresented", {e.unrepresented[0], e.unrepresented[1]}},
          {"objective", e.objective},
          {"seen_iou", {e.seen_iou[0], e.seen_iou[1]}},
          {"seen_flip", e.seen_flip}};
}

json outlines_to_json(const Outlines& outlines) {
  json out = json::array();
  for (const auto& [patch, polygon] : outlines) {
    json vertices = json::array();
    for (const Vec2& v : polygon) vertices.push_back(point(v));
    out.push_back({{"patch", patch}, {"polygon", vertices}});
  }
  return out;
}

json tree_to_json(const LinkageTree& tree) {
  json nodes = json::array();
  for (const LinkageNode& node : tree.nodes) nodes.push_back(node_to_json(node));
  const PullTabOptions& tab = tree.pull_tab;
  return {{"nodes", nodes},
          {"parameter_count", tree.parameter_count()},
          {"pull_tab", {{"enabled", tab.enabled}, {"throw", tab.throw_mm}, {"width", tab.width_mm}, {"handle", tab.handle_mm}}}};
}

namespace {

json made_with_to_json(const MadeWith& made) {
  json j = {{"ground_collision", made.ground_collision}};
  if (made.search) {
    const SearchRequest& s = *made.search;
    j.update({{"preset", s.preset},
              {"seed", s.seed},
              {"max_mechanisms", s.max_mechanisms},
              {"max_extended", s.max_extended},
              {"alternatives", s.alternatives},
              {"time_limit", s.time_limit_s},
              {"refine", s.refine}});
    if (s.target_shift_mm) j["target_shift"] = *s.target_shift_mm;
  }
  return j;
}

bool read_flag(const Reader& r, const json& j, const std::string& where) {
  if (!j.is_boolean()) r.fail(where, "expected true or false");
  return j.get<bool>();
}

MadeWith read_made_with(const Reader& r, const json& j) {
  if (!j.is_object()) r.fail("options", "expected an object");
  MadeWith made;
  if (j.contains("ground_collision")) made.ground_collision = read_flag(r, j["ground_collision"], "options.ground_collision");
  if (!j.contains("preset")) return made;  // hand-built
  SearchRequest s;
  s.preset = r.text(j["preset"], "options.preset");
  const json& seed = r.member(j, "options", "seed");
  if (!seed.is_number_unsigned() && !(seed.is_number_integer() && seed.get<long long>() >= 0))
    r.fail("options.seed", "expected a whole number from 0");
  s.seed = seed.get<std::uint64_t>();
  s.max_mechanisms = r.integer(r.member(j, "options", "max_mechanisms"), "options.max_mechanisms", 0, 1000);
  s.max_extended = r.integer(r.member(j, "options", "max_extended"), "options.max_extended", 0, 1000);
  s.alternatives = r.integer(r.member(j, "options", "alternatives"), "options.alternatives", 0, 1000);
  s.time_limit_s = r.number(r.member(j, "options", "time_limit"), "options.time_limit");
  s.refine = read_flag(r, r.member(j, "options", "refine"), "options.refine");
  if (j.contains("target_shift"))
    s.target_shift_mm = r.number(j["target_shift"], "options.target_shift", 0, 1000, " mm");
  made.search = s;
  return made;
}

json solve_to_json(const SolveSummary& s) {
  return {{"preset", s.preset},
          {"configuration", s.configuration},
          {"evaluations", s.evaluations},
          {"repeats", s.repeats},
          {"seconds", s.seconds},
          {"evaluations_per_second", s.evaluations_per_second},
          {"configurations", s.configurations},
          {"device", s.device},
          {"cancelled", s.cancelled},
          {"timed_out", s.timed_out}};
}

SolveSummary read_solve_summary(const Reader& r, const json& j) {
  if (!j.is_object()) r.fail("solve", "expected an object");
  SolveSummary s;
  for (auto [key, text] : {std::pair{"preset", &s.preset}, std::pair{"configuration", &s.configuration},
                           std::pair{"device", &s.device}})
    if (j.contains(key)) *text = r.text(j[key], std::string("solve.") + key);
  for (auto [key, count] : {std::pair{"evaluations", &s.evaluations}, std::pair{"repeats", &s.repeats},
                            std::pair{"configurations", &s.configurations}})
    if (j.contains(key)) *count = static_cast<long long>(r.number(j[key], std::string("solve.") + key, 0, 1e18));
  for (auto [key, value] : {std::pair{"seconds", &s.seconds}, std::pair{"evaluations_per_second", &s.evaluations_per_second}})
    if (j.contains(key)) *value = r.number(j[key], std::string("solve.") + key);
  for (auto [key, flag] : {std::pair{"cancelled", &s.cancelled}, std::pair{"timed_out", &s.timed_out}})
    if (j.contains(key)) *flag = read_flag(r, j[key], std::string("solve.") + key);
  return s;
}

EnergyTerms read_energy(const Reader& r, const json& e, const std::string& where) {
  EnergyTerms terms;
  terms.E = r.number(r.member(e, where, "E"), where + ".E");
  terms.Ec = r.number(r.member(e, where, "Ec"), where + ".Ec");
  terms.Ea = r.number(r.member(e, where, "Ea"), where + ".Ea");
  terms.Ef = r.number(r.member(e, where, "Ef"), where + ".Ef");
  terms.collision_free = read_flag(r, r.member(e, where, "collision_free"), where + ".collision_free");
  // Designs from before the search ranked by anything but E.
  terms.objective = e.contains("objective") ? r.number(e["objective"], where + ".objective") : terms.E;
  if (e.contains("seen_flip")) terms.seen_flip = r.number(e["seen_flip"], where + ".seen_flip");
  for (const auto& [key, values] : {std::pair{"seen_iou", terms.seen_iou}, std::pair{"redundant", terms.redundant},
                                    std::pair{"unrepresented", terms.unrepresented}}) {
    if (!e.contains(key)) continue;
    const std::string name = where + "." + key;
    const json& pair = r.array(e[key], name);
    if (pair.size() != 2) r.fail(name, "expected two numbers, one per state");
    for (size_t s = 0; s < 2; ++s) values[s] = r.number(pair[s], at(name, s));
  }
  return terms;
}

// `patches`: how many patches the outlines may name.
Outlines read_outlines(const Reader& r, const json& j, const std::string& base, size_t patches) {
  Outlines outlines;
  const json& entries = r.array(j, base);
  for (size_t i = 0; i < entries.size(); ++i) {
    const std::string where = at(base, i);
    const int patch = r.integer(r.member(entries[i], where, "patch"), where + ".patch", 0,
                                static_cast<long long>(patches) - 1);
    if (outlines.count(patch)) r.fail(where + ".patch", "patch " + std::to_string(patch) + " has two outlines");
    const json& polygon = r.array(r.member(entries[i], where, "polygon"), where + ".polygon");
    constexpr size_t kMaxOutlineVertices = 100000;
    if (polygon.size() > kMaxOutlineVertices)
      r.fail(where + ".polygon", "has " + std::to_string(polygon.size()) + " vertices; at most " +
                                     std::to_string(kMaxOutlineVertices));
    Polygon2& outline = outlines[patch];
    for (size_t k = 0; k < polygon.size(); ++k) outline.push_back(r.vec2(polygon[k], at(where + ".polygon", k)));
  }
  return outlines;
}

Fidelity read_fidelity(const Reader& r, const json& j, const std::string& where) {
  try {
    return fidelity_from_json(j, where);
  } catch (const Error& e) {
    throw Error(r.origin() + ": " + e.what());
  }
}

json bounds_to_json(const Eigen::Vector4d& b) { return {b[0], b[1], b[2], b[3]}; }

Eigen::Vector4d read_bounds(const Reader& r, const json& j, const std::string& where) {
  const json& b = r.array(j, where);
  if (b.size() != 4) r.fail(where, "expected [xmin, ymin, xmax, ymax]");
  Eigen::Vector4d bounds;
  for (int k = 0; k < 4; ++k) bounds[k] = r.coordinate(b[k], at(where, static_cast<size_t>(k)));
  if (bounds[0] >= bounds[2] || bounds[1] >= bounds[3]) r.fail(where, "needs xmin < xmax and ymin < ymax");
  return bounds;
}

json alternative_to_json(const Alternative& a) {
  json j = {{"energy", energy_to_json(a.energy)},
            {"configuration", a.configuration},
            {"linkage_tree", tree_to_json(a.tree)}};
  if (a.fidelity) j["fidelity"] = to_json(*a.fidelity);
  if (!a.outlines.empty()) j["outlines"] = outlines_to_json(a.outlines);
  if (a.target_bounds) j["target_bounds"] = bounds_to_json(*a.target_bounds);
  return j;
}

Alternative read_alternative(const Reader& r, const json& j, const std::string& where) {
  // No tree has more patches: each node adds at most four, and the ground.
  constexpr size_t kMaxPatches = 4 * (kMaxTreeMechanisms + kMaxTreeExtendedPatches) + 1;
  Alternative a;
  a.energy = read_energy(r, r.member(j, where, "energy"), where + ".energy");
  a.configuration = r.text(r.member(j, where, "configuration"), where + ".configuration");
  a.tree = read_tree(r, r.member(j, where, "linkage_tree"), where + ".linkage_tree");
  if (j.contains("outlines")) a.outlines = read_outlines(r, j["outlines"], where + ".outlines", kMaxPatches);
  if (j.contains("fidelity")) a.fidelity = read_fidelity(r, j["fidelity"], where + ".fidelity");
  if (j.contains("target_bounds")) a.target_bounds = read_bounds(r, j["target_bounds"], where + ".target_bounds");
  return a;
}

json texture_to_json(const TextureFile& t) {
  return {{"patch", t.patch < 0 ? json(nullptr) : json(t.patch)},
          {"face", t.face > 0 ? "front" : "back"},
          {"path", t.path},
          {"origin", point(t.origin_mm)},
          {"size", point(t.size_mm)}};
}

TextureFile read_texture(const Reader& r, const json& j, const std::string& where, size_t patches) {
  TextureFile t;
  const json& patch_id = r.member(j, where, "patch");  // null: the page
  if (!patch_id.is_null()) t.patch = r.integer(patch_id, where + ".patch", 0, static_cast<long long>(patches) - 1);
  const std::string face = r.text(r.member(j, where, "face"), where + ".face");
  if (face != "front" && face != "back") r.fail(where + ".face", "must be \"front\" or \"back\"");
  t.face = face == "front" ? 1 : -1;
  t.path = r.text(r.member(j, where, "path"), where + ".path");
  t.size_mm = r.vec2(r.member(j, where, "size"), where + ".size");
  if (t.size_mm.x() <= 0 || t.size_mm.y() <= 0) r.fail(where + ".size", "must be positive");
  t.origin_mm = r.vec2(r.member(j, where, "origin"), where + ".origin");
  if ((t.origin_mm + Vec2(t.size_mm.x(), -t.size_mm.y())).cwiseAbs().maxCoeff() > kMaxDesignCoordinateMm)
    r.fail(where + ".size", "reaches past " + std::to_string(static_cast<int>(kMaxDesignCoordinateMm)) +
                                " mm from the page centre");
  return t;
}

json areas_to_json(const CoverageAreas& a, bool with_seen) {
  json j = {{"redundant_mm2", {a.redundant[0], a.redundant[1]}},
            {"unrepresented_mm2", {a.unrepresented[0], a.unrepresented[1]}},
            {"paper_mm2", a.paper}};
  if (with_seen) j["seen_mm2"] = {a.seen[0], a.seen[1]};
  return j;
}

CoverageAreas read_areas(const Reader& r, const json& j, const std::string& where, bool& seen_recorded) {
  CoverageAreas a;
  auto pair = [&](const char* key, double* values) {
    const std::string name = where + "." + key;
    const json& two = r.array(r.member(j, where, key), name);
    if (two.size() != 2) r.fail(name, "expected two numbers, one per state");
    for (size_t s = 0; s < 2; ++s) values[s] = r.number(two[s], at(name, s));
  };
  pair("redundant_mm2", a.redundant);
  pair("unrepresented_mm2", a.unrepresented);
  if (j.contains("seen_mm2"))
    pair("seen_mm2", a.seen);
  else
    seen_recorded = false;
  a.paper = r.number(r.member(j, where, "paper_mm2"), where + ".paper_mm2");
  return a;
}

json refinement_to_json(const RefinementReport& report) {
  json kept = json::array();
  for (const KeptWhole& k : report.kept_whole) kept.push_back({{"patch", k.patch}, {"why", k.why}});
  json j = {{"before", areas_to_json(report.before, report.seen_recorded)},
            {"after", areas_to_json(report.after, report.seen_recorded)},
            {"cropped_patches", report.cropped_patches},
            {"removed_mm2", report.removed_mm2}};
  if (report.grown_recorded) {
    j["grown_patches"] = report.grown_patches;
    j["added_mm2"] = report.added_mm2;
  }
  if (report.kept_whole_recorded) j["kept_whole"] = kept;
  if (report.energy) j["energy"] = energy_to_json(*report.energy);
  return j;
}

RefinementReport read_refinement(const Reader& r, const json& j, size_t patches) {
  RefinementReport report;
  report.before = read_areas(r, r.member(j, "refinement", "before"), "refinement.before", report.seen_recorded);
  report.after = read_areas(r, r.member(j, "refinement", "after"), "refinement.after", report.seen_recorded);
  const json& cropped = r.array(r.member(j, "refinement", "cropped_patches"), "refinement.cropped_patches");
  for (size_t i = 0; i < cropped.size(); ++i)
    report.cropped_patches.push_back(
        r.integer(cropped[i], at("refinement.cropped_patches", i), 0, static_cast<long long>(patches) - 1));
  report.kept_whole_recorded = j.contains("kept_whole");
  if (report.kept_whole_recorded) {
    const json& kept = r.array(j["kept_whole"], "refinement.kept_whole");
    for (size_t i = 0; i < kept.size(); ++i) {
      const std::string where = at("refinement.kept_whole", i);
      KeptWhole k;
      k.patch = r.integer(r.member(kept[i], where, "patch"), where + ".patch", 0, static_cast<long long>(patches) - 1);
      k.why = r.text(r.member(kept[i], where, "why"), where + ".why");
      report.kept_whole.push_back(std::move(k));
    }
  }
  report.removed_mm2 = r.number(r.member(j, "refinement", "removed_mm2"), "refinement.removed_mm2");
  report.grown_recorded = j.contains("grown_patches");
  if (report.grown_recorded) {
    const json& grown = r.array(j["grown_patches"], "refinement.grown_patches");
    for (size_t i = 0; i < grown.size(); ++i)
      report.grown_patches.push_back(
          r.integer(grown[i], at("refinement.grown_patches", i), 0, static_cast<long long>(patches) - 1));
    report.added_mm2 = r.number(r.member(j, "refinement", "added_mm2"), "refinement.added_mm2");
  }
  if (j.contains("energy")) report.energy = read_energy(r, j["energy"], "refinement.energy");
  return report;
}

}  // namespace

json to_json(const Design& d) {
  json j;
  j["format"] = "popup-book/design";
  j["version"] = 1;
  j["units"] = "mm";
  j["page"] = {{"width", d.page_width_mm}, {"height", d.page_height_mm}};
  json patterns = json::object();
  for (const auto& [name, ref] : {std::pair{"source", &d.source}, std::pair{"target", &d.target}})
    if (*ref) patterns[name] = {{"path", (*ref)->path}, {"bounds", bounds_to_json((*ref)->bounds)}};
  j["patterns"] = patterns;
  j["options"] = made_with_to_json(d.options);
  j["linkage_tree"] = tree_to_json(d.tree);
  json patches = json::array();
  for (const Patch& p : d.mechanism.patches) {
    json polygon = json::array();
    for (const Vec2& v : p.polygon) polygon.push_back(point(v));
    patches.push_back({{"id", p.id},
                       {"name", patch_name(p)},
                       {"role", to_string(p.role)},
                       {"node", p.node < 0 ? json(nullptr) : json(p.node)},
                       {"index", p.index},
                       {"body", p.body},
                       {"glued_to", p.glued_to < 0 ? json(nullptr) : json(p.glued_to)},
                       {"polygon", polygon}});
  }
  j["patches"] = patches;
  json hinges = json::array();
  for (const Hinge& h : d.mechanism.hinges)
    hinges.push_back({{"id", h.id},
                      {"patches", {h.patches[0], h.patches[1]}},
                      {"line", {point(h.line[0]), point(h.line[1])}},
                      {"node", h.node < 0 ? json(nullptr) : json(h.node)},
                      {"index", h.index}});
  j["hinges"] = hinges;
  json slits = json::array();
  for (const Slit& s : d.mechanism.slits)
    slits.push_back({{"patch", s.patch}, {"slide_patch", s.slide_patch}, {"line", {point(s.line[0]), point(s.line[1])}}});
  j["slits"] = slits;
  if (!d.motion.t.empty()) {
    json poses = json::array();
    for (const auto& sample : d.motion.poses) {
      json row = json::array();
      for (const Pose& pose : sample) {
        json m = json::array();
        for (int k = 0; k < 16; ++k) m.push_back(pose.matrix()(k / 4, k % 4));
        row.push_back(m);
      }
      poses.push_back(row);
    }
    j["motion"] = {{"t", d.motion.t}, {"poses", poses}};
  }
  if (d.energy) j["energy"] = energy_to_json(*d.energy);
  if (!d.alternatives.empty()) {
    json& alternatives = j["alternatives"] = json::array();
    for (const Alternative& a : d.alternatives) alternatives.push_back(alternative_to_json(a));
  }
  if (!d.textures.empty()) {
    json& textures = j["textures"] = json::array();
    for (const TextureFile& t : d.textures) textures.push_back(texture_to_json(t));
  }
  if (!d.outlines.empty()) j["outlines"] = outlines_to_json(d.outlines);
  if (d.refinement) j["refinement"] = refinement_to_json(*d.refinement);
  if (d.solve) j["solve"] = solve_to_json(*d.solve);
  if (d.fidelity) j["fidelity"] = to_json(*d.fidelity);
  return j;
}

Design design_from_json(const json& j, const std::string& origin, Derived derived) {
  const Reader r(origin);
  if (!j.is_object()) r.fail("top level", "expected a JSON object");
  if (r.text(r.member(j, "top level", "format"), "format") != "popup-book/design")
    r.fail("format", "is not \"popup-book/design\": this is not a popup-book design file");
  const json& version = r.member(j, "top level", "version");
  if (!version.is_number_integer()) r.fail("version", "expected a whole number");
  if (version != 1)
    r.fail("version", "is " + version.dump() + "; this popup-book reads version 1" +
                          (version > 1 ? " (the file was written by a newer popup-book)" : ""));
  if (r.text(r.member(j, "top level", "units"), "units") != "mm") r.fail("units", "must be \"mm\"");
  Design d;
  const json& page = r.member(j, "top level", "page");
  d.page_width_mm = r.number(r.member(page, "page", "width"), "page.width", kMinPageMm, kMaxPageMm, " mm");
  d.page_height_mm = r.number(r.member(page, "page", "height"), "page.height", kMinPageMm, kMaxPageMm, " mm");
  if (j.contains("patterns")) {
    const json& patterns = j["patterns"];
    if (!patterns.is_object()) r.fail("patterns", "expected an object");
    for (const auto& [name, ref] : {std::pair{"source", &d.source}, std::pair{"target", &d.target}}) {
      if (!patterns.contains(name)) continue;
      const std::string where = std::string("patterns.") + name;
      PatternReference p;
      p.path = r.text(r.member(patterns[name], where, "path"), where + ".path");
      p.bounds = read_bounds(r, r.member(patterns[name], where, "bounds"), where + ".bounds");
      *ref = p;
    }
  }
  if (j.contains("options")) d.options = read_made_with(r, j["options"]);
  d.tree = read_tree(r, r.member(j, "top level", "linkage_tree"));
  try {
    d.mechanism = build_mechanism(d.tree);
  } catch (const Error& e) {
    r.fail("linkage_tree", e.what());
  }
  if (j.contains("outlines")) {
    d.outlines = read_outlines(r, j["outlines"], "outlines", d.mechanism.patches.size());
    try {
      apply_outlines(d.mechanism, d.outlines);
    } catch (const Error& e) {
      r.fail("outlines", e.what());
    }
  }
  if (j.contains("refinement")) {
    if (!j["refinement"].is_object()) r.fail("refinement", "expected an object");
    // An empty report is none (it was never written).
    if (!j["refinement"].empty()) d.refinement = read_refinement(r, j["refinement"], d.mechanism.patches.size());
  }
  if (derived == Derived::Verify) {
    if (j.contains("patches")) check_patches(r, j["patches"], d.mechanism);
    check_joints(r, j, d.mechanism);
    if (j.contains("motion")) d.motion = read_motion(r, j["motion"], d.mechanism);
  }
  if (j.contains("energy")) d.energy = read_energy(r, j["energy"], "energy");
  if (j.contains("alternatives")) {
    const json& alternatives = r.array(j["alternatives"], "alternatives");
    for (size_t i = 0; i < alternatives.size(); ++i)
      d.alternatives.push_back(read_alternative(r, alternatives[i], at("alternatives", i)));
  }
  if (j.contains("textures")) {
    const json& textures = r.array(j["textures"], "textures");
    for (size_t i = 0; i < textures.size(); ++i)
      d.textures.push_back(read_texture(r, textures[i], at("textures", i), d.mechanism.patches.size()));
  }
  if (j.contains("solve")) d.solve = read_solve_summary(r, j["solve"]);
  if (j.contains("fidelity")) d.fidelity = read_fidelity(r, j["fidelity"], "fidelity");
  return d;
}

namespace {

// What the parser would choke on or echo in full, refused before it runs:
// nesting deep enough to overflow the stack when the tree is copied, and
// numbers no double holds (or thousands of digits long).
void check_design_text(const std::string& text, const std::string& origin) {
  constexpr size_t kMaxNumberCharacters = 64;  // a double takes 24 at most
  size_t line = 1, line_start = 0;
  int depth = 0;
  auto fail = [&](size_t i, const std::string& what) {
    throw Error(origin + ": line " + std::to_string(line) + ", column " + std::to_string(i - line_start + 1) + ": " + what);
  };
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '"') {  // skip the string: what it holds is no structure
      for (++i; i < text.size() && text[i] != '"'; ++i)
        if (text[i] == '\\') ++i;
    } else if (c == '\n') {
      ++line;
      line_start = i + 1;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxDesignNesting)
        fail(i, "arrays and objects nest deeper than " + std::to_string(kMaxDesignNesting) +
                    " levels; a design file nests far less (is this a design file?)");
    } else if (c == ']' || c == '}') {
      --depth;
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      size_t end = i;
      while (end < text.size() && std::strchr("0123456789+-.eE", text[end]) != nullptr && text[end] != '\0') ++end;
      const std::string number = text.substr(i, end - i);
      if (number.size() > kMaxNumberCharacters)
        fail(i, "a number " + std::to_string(number.size()) + " characters long (" + number.substr(0, 12) +
                    "...); at most " + std::to_string(kMaxNumberCharacters));
      errno = 0;
      const double value = std::strtod(number.c_str(), nullptr);
      if (errno == ERANGE && std::abs(value) > 1.0)
        fail(i, "the number " + number + " is beyond what a double holds (about 1.8e308)");
      i = end - 1;
    }
  }
}

std::string too_large(const std::string& origin, std::uintmax_t bytes) {
  return origin + ": " + std::to_string(bytes >> 20) + " MiB is larger than a design file may be (" +
         std::to_string(kMaxDesignFileBytes >> 20) + " MiB)";
}

}  // namespace

json parse_design_text(const std::string& text, const std::string& origin) {
  if (text.size() > kMaxDesignFileBytes) throw Error(too_large(origin, text.size()));
  check_design_text(text, origin);
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    // The parser's own words, without its exception's name, and short: it
    // quotes what it last read, which may be a whole line.
    std::string what = e.what();
    const size_t tag = what.find("] ");
    if (tag != std::string::npos) what = what.substr(tag + 2);
    if (what.size() > 200) what = what.substr(0, 200) + "...";
    for (char& c : what)  // it quotes raw bytes: keep the message printable text
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
    throw Error(origin + ": not valid JSON (" + what + ")");
  }
}

Design read_design(const std::string& path, Derived derived) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw Error("'" + path + "' is a folder, not a design file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read design file '" + path + "': " + std::strerror(errno));
  const auto size = fs::file_size(path, ec);
  if (!ec && size > kMaxDesignFileBytes) throw Error(too_large(path, size));
  // Read at most one chunk past the limit, whatever the file (a pipe, /dev/zero).
  std::string text;
  char chunk[1 << 16];
  while (in && text.size() <= kMaxDesignFileBytes) {
    in.read(chunk, sizeof chunk);
    text.append(chunk, static_cast<size_t>(in.gcount()));
  }
  if (in.bad()) throw Error("cannot read design file '" + path + "': " + std::strerror(errno));
  Design design = design_from_json(parse_design_text(text, path), path, derived);
  if (!design.fidelity && design.source && design.target) {
    try {
      const auto [source, target] = design_pictures(design, std::filesystem::absolute(path).parent_path().string());
      design.fidelity = fidelity(design.mechanism, source, target);
    } catch (const Error&) {
      // The pictures moved or are gone: the design still reads, without
      // its fidelity (check says why).
    }
  }
  return design;
}

std::pair<Pattern, Pattern> design_pictures(const Design& design, const std::string& design_dir) {
  if (!design.source || !design.target)
    throw Error("the design names no pictures (popup-book solve makes designs with them)");
  auto placed = [&](const PatternReference& ref) {
    std::filesystem::path path = ref.path;
    if (path.is_relative() && !std::filesystem::exists(path)) path = std::filesystem::path(design_dir) / path;
    Pattern p = load_pattern(path.string());
    p.placement.mm_per_px = (ref.bounds[2] - ref.bounds[0]) / p.width_px();
    p.placement.origin_mm = Vec2(ref.bounds[0], ref.bounds[3]);
    return p;
  };
  return {placed(*design.source), placed(*design.target)};
}

void write_design(const Design& design, const std::string& path) {
  const std::string text = to_json(design).dump(1) + "\n";
  // Never a file that reading refuses.
  if (text.size() > kMaxDesignFileBytes)
    throw Error("cannot write the design file '" + path + "': it would be " + std::to_string(text.size() >> 20) +
                " MiB, more than a design file may be (" + std::to_string(kMaxDesignFileBytes >> 20) +
                " MiB); sample the motion less finely");
  write_output_file(path, "design file", text);
}

}  // namespace popup
