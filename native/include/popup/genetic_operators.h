// The operators of the paper's genetic algorithm (section 4.2): genes in
// 0..1 held on a grid of `levels` values, binary tournaments, single-point
// crossover and Gaussian mutation of the genes that are not frozen. The
// random draws are the caller's stream, so that a seed gives one design.
#pragma once

#include <cstddef>
#include <random>
#include <vector>

namespace popup {

using Genes = std::vector<double>;

// The nearest of `levels` (>= 2) evenly spaced values in 0..1.
double quantise(double gene, int levels);

// Two members drawn at random (with replacement) from a population of
// `size`; the index of the one that ranks first (`better(a, b)`: a ranks
// above b), the second drawn on a tie.
template <class Better>
std::size_t tournament(std::size_t size, std::mt19937_64& rng, const Better& better) {
  const std::size_t a = std::uniform_int_distribution<std::size_t>(0, size - 1)(rng);
  const std::size_t b = std::uniform_int_distribution<std::size_t>(0, size - 1)(rng);
  return better(a, b) ? a : b;
}

// Swaps the genes of `x` and `y` from a random cut (1 .. size - 1) on.
// Genomes of fewer than two genes are left as they are.
void single_point_crossover(Genes& x, Genes& y, std::mt19937_64& rng);

// Moves every gene not `frozen` by a normal step of `sigma`, onto the grid.
void mutate(Genes& genes, const std::vector<bool>& frozen, double sigma, int levels, std::mt19937_64& rng);

}  // namespace popup
