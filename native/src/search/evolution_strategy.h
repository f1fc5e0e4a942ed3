// A (mu + lambda) evolution strategy over some of a design's genes, the
// fast growth's refiner (fast_growth.h). It goes a generation at a time, so
// that several can share each batch of evaluations (small batches leave
// cores idle), each drawing on its own random stream.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "popup/genetic_operators.h"
#include "popup/search_space.h"
#include "search_evaluator.h"

namespace popup {

class Evolution {
 public:
  // Starts from `start`, varying only the genes in `active`: random ones
  // where `randomise`, else `start` itself and lambda - 1 normal steps of
  // `step` around it.
  Evolution(const Configuration& c, const Genes& start, std::vector<int> active, bool randomise, int lambda,
            int generations, double step, std::uint64_t seed);

  const Configuration& configuration() const { return configuration_; }
  bool done() const { return proposed_.empty(); }
  // What to evaluate next, and the bound: a child only matters if it beats
  // the worst parent kept.
  const std::vector<Genes>& proposed() const { return proposed_; }
  double bound() const { return bound_; }

  // The scores of what was proposed; proposes the next generation, if any.
  void take(const std::vector<Score>& scores);

  Candidate best() const;

 private:
  Configuration configuration_;
  std::vector<int> active_;
  int lambda_, mu_, generations_, generation_ = 0;
  double sigma_;
  std::mt19937_64 rng_;
  std::vector<Genes> population_, proposed_;  // population_: the parents kept, once scored
  std::vector<Score> scores_;
  std::vector<size_t> parent_of_;  // of each proposed child
  double bound_ = kNoBound;

  double uniform() { return std::uniform_real_distribution<double>(0.0, 1.0)(rng_); }
  double normal(double sigma) { return std::normal_distribution<double>(0.0, sigma)(rng_); }
  size_t pick(size_t n) { return std::uniform_int_distribution<size_t>(0, n - 1)(rng_); }
};

}  // namespace popup
