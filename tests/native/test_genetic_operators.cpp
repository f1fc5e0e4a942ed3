// The paper GA's operators on their own: a broken one would otherwise only
// show as a worse design.
#include "popup/genetic_operators.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

namespace popup::testing {
namespace {

TEST(GeneticOperators, QuantiseKeepsGenesOnTheGridWithinZeroToOne) {
  EXPECT_DOUBLE_EQ(quantise(-0.3, 5), 0.0);
  EXPECT_DOUBLE_EQ(quantise(1.7, 5), 1.0);
  EXPECT_DOUBLE_EQ(quantise(0.3, 5), 0.25);   // grid 0, 0.25, 0.5, 0.75, 1
  EXPECT_DOUBLE_EQ(quantise(0.4, 5), 0.5);
  EXPECT_DOUBLE_EQ(quantise(0.5, 2), 1.0);    // rounds half up
  EXPECT_DOUBLE_EQ(quantise(0.49, 2), 0.0);
}

TEST(GeneticOperators, ATournamentIsWonByTheBetterOfTwoDrawn) {
  // Member i ranks by i (0 best). With two draws with replacement, member i
  // wins when the other draw is no better: P = (2 (n - i) - 1) / n^2.
  constexpr size_t n = 10;
  constexpr int trials = 200000;
  std::mt19937_64 rng(7);
  std::vector<int> wins(n, 0);
  for (int t = 0; t < trials; ++t) ++wins[tournament(n, rng, [](size_t a, size_t b) { return a < b; })];
  for (size_t i = 0; i < n; ++i) {
    const double expected = (2.0 * static_cast<double>(n - i) - 1.0) / static_cast<double>(n * n);
    EXPECT_NEAR(wins[i] / static_cast<double>(trials), expected, 0.004) << "member " << i;
  }
}

TEST(GeneticOperators, CrossoverSwapsTheTailsFromOneCut) {
  const Genes a = {0.1, 0.2, 0.3, 0.4, 0.5}, b = {0.6, 0.7, 0.8, 0.9, 1.0};
  std::mt19937_64 rng(3);
  std::set<size_t> cuts;
  for (int t = 0; t < 500; ++t) {
    Genes x = a, y = b;
    single_point_crossover(x, y, rng);
    // x = a[0, cut) + b[cut, n) and y the complement, for one cut in 1..n-1.
    size_t cut = 0;
    while (cut < a.size() && x[cut] == a[cut]) ++cut;
    ASSERT_GE(cut, 1u);
    ASSERT_LE(cut, a.size() - 1);
    for (size_t k = 0; k < a.size(); ++k) {
      EXPECT_EQ(x[k], k < cut ? a[k] : b[k]);
      EXPECT_EQ(y[k], k < cut ? b[k] : a[k]);
    }
    cuts.insert(cut);
  }
  EXPECT_EQ(cuts.size(), a.size() - 1);  // every cut happens
  Genes one = {0.5}, other = {0.25};
  single_point_crossover(one, other, rng);
  EXPECT_EQ(one, Genes{0.5});
}

TEST(GeneticOperators, MutationMovesOnlyFreeGenesOntoTheGrid) {
  constexpr int levels = 1024;
  std::mt19937_64 rng(11);
  const std::vector<bool> frozen = {true, false, true, false};
  double moved = 0.0, step = 0.0;
  int free_genes = 0;
  for (int t = 0; t < 2000; ++t) {
    Genes g = {0.5, 0.5, 0.25, 0.5};
    mutate(g, frozen, 0.1, levels, rng);
    EXPECT_EQ(g[0], 0.5);
    EXPECT_EQ(g[2], 0.25);
    for (int k : {1, 3}) {
      EXPECT_GE(g[k], 0.0);
      EXPECT_LE(g[k], 1.0);
      EXPECT_NEAR(g[k] * (levels - 1), std::round(g[k] * (levels - 1)), 1e-9);
      moved += g[k] - 0.5;
      step += (g[k] - 0.5) * (g[k] - 0.5);
      ++free_genes;
    }
  }
  EXPECT_NEAR(moved / free_genes, 0.0, 0.01);                 // unbiased
  EXPECT_NEAR(std::sqrt(step / free_genes), 0.1, 0.01);      // of the step asked
}

}  // namespace
}  // namespace popup::testing
