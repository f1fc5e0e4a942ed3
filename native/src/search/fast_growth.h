// The fast preset's strategy: the better of the two roots, then the tree
// grown one node at a time while a node pays for itself and the budget
// lasts; that again from a new root for each restart (each on the next
// placement of the target picture, solver.h), and the best trees
// grown polished and put forward as the design and its alternatives. Each
// way of growing by one node is screened on a few random placements, an EP
// also on a few aimed at the picture still bare (all of them one batch);
// only the most promising are refined
// by evolution strategies (evolution_strategy.h) over the new node's genes
// and then over all of them, side by side. The budget is counted, not
// timed: same seed, same design.
#pragma once

#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "evolution_strategy.h"
#include "popup/solver.h"
#include "search_evaluator.h"

namespace popup {

class FastGrowth {
 public:
  // `designs_wanted`: how many of the grown trees are polished.
  FastGrowth(Evaluator& evaluator, const FastGrowthOptions& options, int max_mechanisms, int max_extended,
             int designs_wanted, std::uint64_t seed);
  // Throws SearchStopped; what was found so far is in the evaluator's
  // archive, and each growth finished and the best design met are among
  // its finalists.
  void run();

 private:
  Evaluator& evaluator_;
  FastGrowthOptions options_;
  int max_mechanisms_, max_extended_, designs_wanted_;
  std::mt19937_64 rng_;

  // The better of the two roots, each evolved from random genes, on one
  // placement of the target picture.
  Candidate best_root(int placement);
  // Grows the tree from `current` until no node pays or the evaluations
  // counted reach `budget_end`.
  Candidate grow(Candidate current, long long budget_end);
  Candidate polish(const Candidate& current);
  Evolution evolution(const Configuration& c, const Genes& start, const std::vector<int>& active, bool randomise,
                      int lambda, int generations, double step);
  // Runs the evolutions side by side: each generation of all of them is one batch.
  std::vector<Candidate> evolve_together(std::vector<Evolution> evolutions);
  Candidate evolve(const Configuration& c, const Genes& start, const std::vector<int>& active, bool randomise,
                   int lambda, int generations, double step);
  Genes random_genes(int n);
  // Aimed placements of a new EP (fast_growth.cpp).
  struct SeenNow;
  std::optional<SeenNow> seen_now(const Candidate& current) const;
  Genes aimed_genes(const SeenNow& seen, const NodeSpec& spec, double price) const;
};

}  // namespace popup
