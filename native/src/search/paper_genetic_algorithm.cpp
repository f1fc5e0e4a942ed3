#include "paper_genetic_algorithm.h"

#include <algorithm>
#include <map>
#include <set>
#include <string>

#include "popup/error.h"
#include "popup/flat_state.h"
#include "popup/motion.h"

namespace popup {

PaperGeneticAlgorithm::PaperGeneticAlgorithm(Evaluator& evaluator, const PaperGaOptions& options, int max_mechanisms,
                                             int max_extended, std::uint64_t seed)
    : evaluator_(evaluator), options_(options), max_mechanisms_(max_mechanisms), max_extended_(max_extended),
      rng_(seed) {}

void PaperGeneticAlgorithm::run() {
  std::vector<Configuration> queue;
  for (NodeType type : {NodeType::PM, NodeType::VM}) {
    Configuration c;
    c.nodes.push_back(NodeSpec{type, -1, LinkageKind::Root, 0, 0, 0, false, 0});
    queue.push_back(c);
  }
  std::set<std::string> seen;
  const long long per_configuration =
      static_cast<long long>(options_.runs) * options_.generations * options_.population;
  evaluator_.plan(per_configuration * 2);
  for (size_t i = 0; i < queue.size(); ++i) {
    const Configuration c = queue[i];
    if (!seen.insert(c.describe()).second) continue;
    search(c);
    for (Configuration& next : expansions(c, max_mechanisms_, max_extended_)) queue.push_back(std::move(next));
    evaluator_.plan(per_configuration * static_cast<long long>(queue.size()));
  }
}

void PaperGeneticAlgorithm::search(const Configuration& c) {
  const int n = c.gene_count();
  const int levels = options_.levels;
  std::vector<bool> frozen(static_cast<size_t>(n), false);
  Candidate best;
  for (int run = 0; run < options_.runs; ++run) {
    std::map<Genes, Score> known;  // every genome of this run evaluated so far
    std::vector<Genes> population;
    for (int i = 0; i < options_.population; ++i) {
      Genes g(static_cast<size_t>(n));
      for (double& x : g) x = uniform();
      for (int k = 0; k < n; ++k) g[k] = frozen[k] && !best.genes.empty() ? best.genes[k] : quantise(g[k], levels);
      population.push_back(std::move(g));
    }
    std::vector<Score> scores = evaluator_.evaluate_distinct(c, population, known);
    for (int generation = 1; generation < options_.generations; ++generation) {
      auto better = [&](size_t a, size_t b) { return scores[a] < scores[b]; };
      std::vector<Genes> next;
      while (static_cast<int>(next.size()) < options_.population) {
        Genes x = population[tournament(population.size(), rng_, better)];
        Genes y = population[tournament(population.size(), rng_, better)];
        if (uniform() < options_.crossover) single_point_crossover(x, y, rng_);
        for (Genes* g : {&x, &y}) {
          if (uniform() < options_.mutation) mutate(*g, frozen, options_.mutation_step, levels, rng_);
          next.push_back(std::move(*g));
        }
      }
      next.resize(static_cast<size_t>(options_.population));
      population = std::move(next);
      scores = evaluator_.evaluate_distinct(c, population, known);
    }
    const size_t i = static_cast<size_t>(std::min_element(scores.begin(), scores.end()) - scores.begin());
    if (best.genes.empty() || scores[i] < best.score) best = Candidate{c, population[i], scores[i]};
    if (options_.greedy_acceleration && best.score.tier == 0) freeze_good_vertices(c, best.genes, frozen);
  }
}

// Section 4.2.2: a vertex is good when it lies on a pattern boundary in
// one state and, in the other, on that pattern's boundary or inside it
// (patches that flip) or hidden under other patches (patches that do
// not). The genes that place good vertices are frozen.
void PaperGeneticAlgorithm::freeze_good_vertices(const Configuration& c, const Genes& genes,
                                                 std::vector<bool>& frozen) const {
  LinkageTree tree;
  Mechanism m;
  try {
    tree = decode(c, genes, evaluator_.space());
    m = build_mechanism(tree, evaluator_.build_options());
  } catch (const Error&) {
    return;
  }
  const EnergyModel& model = evaluator_.model(0);  // the paper preset places the pictures once
  const double tol = 1.5 * model.options().raster_mm;
  const FlatLayout end_layout = flat_layout(m, FlatState::Transformed);
  const VisibilityRaster end_view = visibility(end_layout, model.options().raster_mm, model.grid_bounds());
  const std::vector<Pose> end = body_poses(m, 1.0);
  auto good = [&](const Vec2& v, int patch) {
    const Vec3 q3 = end[m.patches[patch].body] * lift(v);
    const Vec2 q(q3.x(), q3.y());
    const bool flips = end_layout.face[patch] < 0;
    const bool edge0 = model.boundary_distance(0, v) <= tol;
    const bool edge1 = model.boundary_distance(1, q) <= tol;
    if (flips) return (edge0 && (edge1 || model.inside(1, q))) || (edge1 && model.inside(0, v));
    const int col = static_cast<int>((q.x() - end_view.origin_mm.x()) / end_view.mm_per_px);
    const int row = static_cast<int>((end_view.origin_mm.y() - q.y()) / end_view.mm_per_px);
    const bool hidden = col >= 0 && row >= 0 && col < end_view.width && row < end_view.height &&
                        end_view.at(col, row) != patch && end_view.at(col, row) >= 0;
    return edge0 && hidden;
  };
  const std::vector<int> offsets = c.gene_offsets();
  for (size_t i = 0; i < c.nodes.size(); ++i) {
    const NodeSpec& spec = c.nodes[i];
    if (spec.type == NodeType::EP) {
      for (int v = 0; v < spec.ep_vertices; ++v) {
        int patch = -1;
        for (const Patch& p : m.patches)
          if (p.node == static_cast<int>(i)) patch = p.id;
        const std::vector<double>& params = tree.nodes[i].parameters;
        if (patch >= 0 && good(Vec2(params[2 * v], params[2 * v + 1]), patch))
          frozen[offsets[i] + 2 * v] = frozen[offsets[i] + 2 * v + 1] = true;
      }
      continue;
    }
    if (spec.type == NodeType::SM) continue;
    // Hinge segment genes start after the line genes of each kind of node.
    const int first = spec.parent < 0 ? (spec.type == NodeType::PM ? 4 : 5) : (spec.type == NodeType::PM ? 2 : 3);
    for (const Hinge& h : m.hinges) {
      if (h.node != static_cast<int>(i) || h.index == 0) continue;
      if (good(h.line[0], h.patches[0]) && good(h.line[1], h.patches[0])) {
        const int k = offsets[i] + first + 2 * (h.index - 1);
        frozen[k] = frozen[k + 1] = true;
      }
    }
  }
}

}  // namespace popup
