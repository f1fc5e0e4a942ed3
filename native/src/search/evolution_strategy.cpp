#include "evolution_strategy.h"

#include <algorithm>

namespace popup {

namespace {

// The parents kept: a quarter of each generation, at least two.
constexpr int kParentShare = 4, kMinParents = 2;
// A child is first crossed with another parent (uniformly, gene by gene)
// this often, then each active gene is stepped with this probability.
constexpr double kCrossover = 0.3, kGeneSwap = 0.5, kGeneStep = 0.5;
// Rechenberg's one-fifth rule: the step widens while more than a fifth of
// the children beat their parent, and narrows otherwise, within bounds.
constexpr int kSuccessShare = 5;
constexpr double kWiden = 1.25, kNarrow = 0.8, kMinStep = 0.002, kMaxStep = 0.5;

}  // namespace

Evolution::Evolution(const Configuration& c, const Genes& start, std::vector<int> active, bool randomise, int lambda,
                     int generations, double step, std::uint64_t seed)
    : configuration_(c), active_(std::move(active)), lambda_(lambda), mu_(std::max(kMinParents, lambda / kParentShare)),
      generations_(generations), sigma_(step), rng_(seed) {
  for (int i = 0; i < lambda; ++i) {
    Genes g = start;
    if (randomise || i > 0)
      for (int k : active_) g[k] = randomise ? uniform() : std::clamp(g[k] + normal(sigma_), 0.0, 1.0);
    proposed_.push_back(std::move(g));
  }
}

void Evolution::take(const std::vector<Score>& scores) {
  if (population_.empty()) {
    population_ = std::move(proposed_);
    scores_ = scores;
  } else {
    int improved = 0;
    for (size_t i = 0; i < scores.size(); ++i) improved += scores[i] < scores_[parent_of_[i]];
    sigma_ *= improved * kSuccessShare > static_cast<int>(scores.size()) ? kWiden : kNarrow;
    sigma_ = std::clamp(sigma_, kMinStep, kMaxStep);
    population_.insert(population_.end(), proposed_.begin(), proposed_.end());
    scores_.insert(scores_.end(), scores.begin(), scores.end());
  }
  proposed_.clear();
  parent_of_.clear();
  if (++generation_ >= generations_) return;

  std::vector<size_t> order(population_.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return scores_[a] < scores_[b]; });
  std::vector<Genes> parents;
  std::vector<Score> parent_scores;
  for (int i = 0; i < mu_ && i < static_cast<int>(order.size()); ++i) {
    parents.push_back(population_[order[i]]);
    parent_scores.push_back(scores_[order[i]]);
  }
  for (int i = 0; i < lambda_ - mu_; ++i) {
    const size_t p = pick(parents.size());
    Genes g = parents[p];
    if (uniform() < kCrossover) {
      const Genes& other = parents[pick(parents.size())];
      for (int k : active_)
        if (uniform() < kGeneSwap) g[k] = other[k];
    }
    for (int k : active_)
      if (uniform() < kGeneStep) g[k] = std::clamp(g[k] + normal(sigma_), 0.0, 1.0);
    proposed_.push_back(std::move(g));
    parent_of_.push_back(p);
  }
  const Score& worst = parent_scores.back();
  bound_ = worst.tier == 0 ? worst.energy : kNoBound;
  population_ = std::move(parents);
  scores_ = std::move(parent_scores);
}

Candidate Evolution::best() const {
  const size_t i = static_cast<size_t>(std::min_element(scores_.begin(), scores_.end()) - scores_.begin());
  return Candidate{configuration_, population_[i], scores_[i]};
}

}  // namespace popup
