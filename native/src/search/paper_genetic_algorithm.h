// The paper preset's strategy (section 4.2.2): every configuration within
// the limits, smallest first, each searched by the GA on integer-encoded
// genes (genetic_operators.h), with the greedy acceleration that freezes
// the genes of good vertices between runs.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "popup/solver.h"
#include "search_evaluator.h"

namespace popup {

class PaperGeneticAlgorithm {
 public:
  PaperGeneticAlgorithm(Evaluator& evaluator, const PaperGaOptions& options, int max_mechanisms, int max_extended,
                        std::uint64_t seed);
  // Throws SearchStopped; what was found so far is in the evaluator's archive.
  void run();

 private:
  Evaluator& evaluator_;
  PaperGaOptions options_;
  int max_mechanisms_, max_extended_;
  std::mt19937_64 rng_;

  void search(const Configuration& c);
  void freeze_good_vertices(const Configuration& c, const Genes& genes, std::vector<bool>& frozen) const;
  double uniform() { return std::uniform_real_distribution<double>(0.0, 1.0)(rng_); }
};

}  // namespace popup
