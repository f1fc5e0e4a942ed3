#include "fast_growth.h"

#include <algorithm>
#include <cmath>

#include "popup/flat_state.h"

namespace popup {

namespace {

std::vector<int> all_genes(const Configuration& c) {
  std::vector<int> k(static_cast<size_t>(c.gene_count()));
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<int>(i);
  return k;
}

// The price of a cell of paper seen outside the pictures, against one of a
// picture shown, for the k-th aimed placement: 0.5, 1, 2, ...
double aimed_price(int k) { return 0.5 * std::pow(2.0, k); }

}  // namespace

// The tree as it is, seen from above in both flat states, and where each
// body's points lie in the transformed one: what a new EP could add.
struct FastGrowth::SeenNow {
  const EnergyModel* model = nullptr;  // the tree's placement's
  Mechanism mechanism;
  VisibilityRaster rasters[2];
  std::vector<Pose> end;

  bool uncovered(int state, const Vec2& p, bool& in_frame) const {
    const long k = rasters[state].index_at(p);
    in_frame = k >= 0;
    return in_frame && rasters[state].patch[static_cast<size_t>(k)] < 0;
  }
};

std::optional<FastGrowth::SeenNow> FastGrowth::seen_now(const Candidate& current) const {
  try {
    SeenNow seen;
    seen.mechanism = build_mechanism(decode(current.configuration, current.genes, evaluator_.space()),
                                     evaluator_.build_options());
    seen.model = &evaluator_.model(current.configuration.placement);
    const EnergyModel& model = *seen.model;
    FlatLayout layouts[2];
    double cell_area = 0.0;
    EnergyTerms terms;
    if (!model.flat_layouts(seen.mechanism, layouts, cell_area, terms)) return std::nullopt;
    for (int st = 0; st < 2; ++st) seen.rasters[st] = visibility(layouts[st], model.options().raster_mm, model.grid_bounds());
    seen.end = body_poses(seen.mechanism, 1.0);
    return seen;
  } catch (const std::exception&) {
    return std::nullopt;  // the tree no longer builds: nothing to aim at
  }
}

// Each point of the new EP, in its host's flat frame, is worth what it shows
// of a picture where nothing does yet, less `price` where it would be seen
// outside the picture; nothing where refinement would cut it (seen inside
// neither picture) or other paper lies already.
Genes FastGrowth::aimed_genes(const SeenNow& seen, const NodeSpec& spec, double price) const {
  const auto host = std::find_if(seen.mechanism.patches.begin(), seen.mechanism.patches.end(), [&](const Patch& p) {
    return p.node == spec.parent && p.index == spec.host_patch;
  });
  if (host == seen.mechanism.patches.end()) return Genes(static_cast<size_t>(gene_count(spec)), 0.5);
  const EnergyModel& model = *seen.model;
  const Pose& end = seen.end[static_cast<size_t>(host->body)];
  return aimed_extended_genes(spec, seen.mechanism, evaluator_.space(), [&](const Vec2& q) {
    const Vec3 moved = end * lift(q);
    const Vec2 at[2] = {q, Vec2(moved.x(), moved.y())};
    double gain = 0.0;
    bool kept = false;
    for (int st = 0; st < 2; ++st) {
      bool in_frame = false;
      if (!seen.uncovered(st, at[st], in_frame)) {
        if (!in_frame) return -1e3;  // the design would leave the frame
        continue;
      }
      const bool inside = model.inside(st, at[st]);
      gain += inside ? 1.0 : -price;
      kept = kept || inside;
    }
    return kept ? gain : 0.0;
  });
}

FastGrowth::FastGrowth(Evaluator& evaluator, const FastGrowthOptions& options, int max_mechanisms, int max_extended,
                       int designs_wanted, std::uint64_t seed)
    : evaluator_(evaluator), options_(options), max_mechanisms_(max_mechanisms), max_extended_(max_extended),
      designs_wanted_(designs_wanted), rng_(seed) {}

Genes FastGrowth::random_genes(int n) {
  Genes g(static_cast<size_t>(n));
  for (double& x : g) x = std::uniform_real_distribution<double>(0.0, 1.0)(rng_);
  return g;
}

Evolution FastGrowth::evolution(const Configuration& c, const Genes& start, const std::vector<int>& active,
                                bool randomise, int lambda, int generations, double step) {
  return Evolution(c, start, active, randomise, lambda, generations, step, rng_());
}

std::vector<Candidate> FastGrowth::evolve_together(std::vector<Evolution> evolutions) {
  for (;;) {
    std::vector<Trial> trials;
    std::vector<size_t> first;  // each evolution's first trial
    for (const Evolution& e : evolutions) {
      first.push_back(trials.size());
      for (const Genes& g : e.proposed()) trials.push_back(Trial{&e.configuration(), g, e.bound()});
    }
    first.push_back(trials.size());
    if (trials.empty()) break;
    const std::vector<Score> scores = evaluator_.evaluate(trials);
    for (size_t k = 0; k < evolutions.size(); ++k)
      if (!evolutions[k].done())
        evolutions[k].take(std::vector<Score>(scores.begin() + static_cast<long>(first[k]),
                                              scores.begin() + static_cast<long>(first[k + 1])));
  }
  std::vector<Candidate> best;
  for (const Evolution& e : evolutions) best.push_back(e.best());
  return best;
}

Candidate FastGrowth::evolve(const Configuration& c, const Genes& start, const std::vector<int>& active,
                             bool randomise, int lambda, int generations, double step) {
  std::vector<Evolution> one;
  one.push_back(evolution(c, start, active, randomise, lambda, generations, step));
  return evolve_together(std::move(one)).front();
}

Candidate FastGrowth::best_root(int placement) {
  std::vector<Evolution> roots;
  for (NodeType type : {NodeType::PM, NodeType::VM}) {
    Configuration c;
    c.placement = placement;
    c.nodes.push_back(NodeSpec{type, -1, LinkageKind::Root, 0, 0, 0, false, 0});
    roots.push_back(evolution(c, Genes(static_cast<size_t>(c.gene_count()), 0.5), all_genes(c), true,
                              options_.root_population, options_.root_generations, options_.root_step));
  }
  // The root that scores best alone grows. Growing the second best too,
  // each on half the budget, did worse on the bench pairs (mean IoU 0.776
  // against 0.785), and on twice the budget barely better (0.789).
  Candidate root;
  for (const Candidate& found : evolve_together(std::move(roots)))
    if (root.configuration.nodes.empty() || found.score < root.score) root = found;
  return root;
}

void FastGrowth::run() {
  evaluator_.plan(options_.restarts * options_.evaluation_budget);
  std::vector<Candidate> grown;  // best first
  size_t polishing = ~size_t{0};  // none yet
  const auto put_forward = [&] {
    std::stable_sort(grown.begin(), grown.end(), [](const Candidate& a, const Candidate& b) { return a.score < b.score; });
    evaluator_.set_finalists(grown);
  };
  try {
    for (int r = 0; r < options_.restarts; ++r) {
      const long long budget_end = evaluator_.evaluations() + options_.evaluation_budget;  // the root's included
      grown.push_back(grow(best_root(r % evaluator_.placements()), budget_end));
      put_forward();
    }
    const size_t polished = std::min(grown.size(), static_cast<size_t>(designs_wanted_));
    evaluator_.plan(evaluator_.evaluations() +
                    static_cast<long long>(polished) * options_.polish_population * options_.polish_generations);
    for (polishing = 0; polishing < polished; ++polishing) {
      grown[polishing] = polish(grown[polishing]);
      evaluator_.set_finalists(grown);  // a stop keeps those polished so far
    }
    put_forward();
  } catch (const SearchStopped&) {
    // The growth or polish cut short may have met the best design yet: it
    // is put forward too, in place of the tree it was polishing.
    const Candidate& best = evaluator_.best();
    if (!best.configuration.nodes.empty() &&
        std::none_of(grown.begin(), grown.end(), [&](const Candidate& c) { return c.genes == best.genes; })) {
      if (polishing < grown.size() && grown[polishing].configuration.key() == best.configuration.key())
        grown[polishing] = best;
      else
        grown.push_back(best);
    }
    put_forward();
    throw;
  }
}

Candidate FastGrowth::grow(Candidate current, long long budget_end) {
  current = evolve(current.configuration, current.genes, all_genes(current.configuration), false,
                   options_.settle_population, options_.settle_generations, options_.settle_step);
  while (evaluator_.evaluations() < budget_end) {
    const std::vector<Configuration> ways = expansions(current.configuration, max_mechanisms_, max_extended_);
    if (ways.empty()) break;
    // Screen every way of growing the tree by one node on a few placements,
    // all in one batch: random ones, and for an EP first a few aimed at the
    // picture still bare. Growing only matters where it beats the tree as it is.
    const size_t samples = static_cast<size_t>(options_.screen_samples);
    const double to_beat = current.score.tier == 0 ? current.score.energy : kNoBound;
    const std::optional<SeenNow> seen = seen_now(current);
    std::vector<Trial> trials;
    for (const Configuration& c : ways)
      for (size_t s = 0; s < samples; ++s) {
        Genes g = current.genes;
        const NodeSpec& added = c.nodes.back();
        const bool aimed = seen && added.type == NodeType::EP && static_cast<int>(s) < options_.aimed_samples;
        const Genes extra = aimed ? aimed_genes(*seen, added, aimed_price(static_cast<int>(s)))
                                  : random_genes(gene_count(added));
        g.insert(g.end(), extra.begin(), extra.end());
        trials.push_back(Trial{&c, std::move(g), to_beat});
      }
    const std::vector<Score> scores = evaluator_.evaluate(trials);
    std::vector<Candidate> screened;
    for (size_t o = 0; o < ways.size(); ++o) {
      const auto first = scores.begin() + static_cast<long>(o * samples);
      const size_t best =
          static_cast<size_t>(std::min_element(first, first + static_cast<long>(samples)) - scores.begin());
      screened.push_back(Candidate{ways[o], trials[best].genes, scores[best]});
    }
    std::stable_sort(screened.begin(), screened.end(),
                     [](const Candidate& a, const Candidate& b) { return a.score < b.score; });
    // The most promising refined side by side: the new node's genes first, then all.
    std::vector<Evolution> new_genes, all;
    for (int i = 0; i < options_.refine_candidates && i < static_cast<int>(screened.size()); ++i) {
      const Candidate& s = screened[i];
      if (s.score.tier == 2) break;
      std::vector<int> fresh;
      const int first = s.configuration.gene_count() - gene_count(s.configuration.nodes.back());
      for (int k = first; k < s.configuration.gene_count(); ++k) fresh.push_back(k);
      new_genes.push_back(evolution(s.configuration, s.genes, fresh, false, options_.new_node_population,
                                    options_.new_node_generations, options_.new_node_step));
    }
    for (const Candidate& r : evolve_together(std::move(new_genes)))
      all.push_back(evolution(r.configuration, r.genes, all_genes(r.configuration), false, options_.joint_population,
                              options_.joint_generations, options_.joint_step));
    Candidate grown;
    for (const Candidate& r : evolve_together(std::move(all)))
      if (grown.configuration.nodes.empty() || r.score < grown.score) grown = r;
    const double worth = std::max(options_.min_gain, options_.min_relative_gain * current.score.energy);
    if (grown.configuration.nodes.empty() ||
        !(grown.score.tier <= current.score.tier && grown.score.energy < current.score.energy - worth))
      break;
    current = grown;
  }
  return current;
}

Candidate FastGrowth::polish(const Candidate& current) {
  return evolve(current.configuration, current.genes, all_genes(current.configuration), false,
                options_.polish_population, options_.polish_generations, options_.polish_step);
}

}  // namespace popup
