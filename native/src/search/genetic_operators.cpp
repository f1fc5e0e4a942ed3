#include "popup/genetic_operators.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace popup {

double quantise(double gene, int levels) {
  const double steps = levels - 1;
  return std::round(std::clamp(gene, 0.0, 1.0) * steps) / steps;
}

void single_point_crossover(Genes& x, Genes& y, std::mt19937_64& rng) {
  const std::size_t n = std::min(x.size(), y.size());
  if (n < 2) return;
  const std::size_t cut = 1 + std::uniform_int_distribution<std::size_t>(0, n - 2)(rng);
  for (std::size_t k = cut; k < n; ++k) std::swap(x[k], y[k]);
}

void mutate(Genes& genes, const std::vector<bool>& frozen, double sigma, int levels, std::mt19937_64& rng) {
  for (std::size_t k = 0; k < genes.size(); ++k)
    if (k >= frozen.size() || !frozen[k])
      genes[k] = quantise(genes[k] + std::normal_distribution<double>(0.0, sigma)(rng), levels);
}

}  // namespace popup
