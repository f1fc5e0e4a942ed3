// The optimiser: two pictures in, ranked designs out.
//
// Preset `paper` is the published method (section 4.2.2): linkage trees of
// at most 5 basic mechanisms and 12 EPs, taken smallest first; per
// configuration a GA on integer-encoded parameters (random initial
// population, Gaussian mutation, single-point crossover, tournament
// selection; 10 runs x 50 generations x 1000 individuals, crossover 0.4,
// mutation 0.3) with the greedy acceleration that fixes good vertices
// between runs. A genome met again within a run (a child neither crossed
// nor mutated) keeps the score it got: evaluated once, the same result.
//
// Preset `fast` (the default) ranks by what a reader sees once refinement has
// cut the paper no one needs (energy.h, Objective::Seen), and grows the tree
// instead of enumerating it: the
// best root first, then one node at a time, each candidate screened on a
// few placements (random, and for an EP also aimed at the picture no paper
// shows yet) and only the most promising refined by an
// evolution strategy over the new node's genes and then over all of them;
// it stops when no node improves the energy. The screening of all
// candidates is one batch and the refinements run side by side, so that
// many cores have enough to do. Collisions are checked on a
// coarse sampling while searching and on the fine one for the designs
// reported, which carry the real energy of the real mechanism.
//
// Both are deterministic for a seed: every random choice is made on the
// calling thread, and candidates are evaluated (on all cores) as pure
// functions of their genes, so the thread count does not change the result.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "popup/energy.h"
#include "popup/gpu_evaluation.h"
#include "popup/linkage_tree.h"
#include "popup/pattern.h"
#include "popup/search_space.h"

namespace popup {

enum class Preset { Fast, Paper };
const char* to_string(Preset preset);
Preset preset_from_string(const std::string& name);  // throws popup::Error

// The fast preset's search (its strategy is native/src/search/fast_growth.h): the
// effort it spends, and the size and step of each evolution strategy it
// runs. A step is the standard deviation of a gene's change (genes lie in
// 0..1); a population is the strategy's lambda.
struct FastGrowthOptions {
  // The two roots (a PM and a VM), each evolved from random genes.
  int root_population = 48;
  int root_generations = 30;
  double root_step = 0.15;
  // The better root settled on all its genes before it grows.
  int settle_population = 24;
  int settle_generations = 12;
  double settle_step = 0.05;
  // Every way of growing the tree by one node is screened on this many
  // placements of the new node. Forty for a new PM or VM, not counted
  // against the growth budget, put a child mechanism into six of the nine
  // bench pairs' designs (two before) but did not show the pictures better:
  // mean IoU 0.890 / 0.904 / 0.890 against 0.895 / 0.898 / 0.898, seeds 1-3.
  int screen_samples = 10;
  // Of an EP's placements this many are aimed, the rest random: at the
  // picture no paper shows yet, each at its own price for paper that would
  // be seen outside the pictures (fast_growth.cpp). On the nine bench pairs
  // over seeds 1-6, 3 against none: mean IoU 0.788 against 0.785, and the
  // tenth percentile state 0.61 against 0.59.
  int aimed_samples = 3;
  long long evaluation_budget = 8000;  // a growth stops once this many are spent
  // Independent growths, each from a root of its own on a budget of its
  // own; the best grown trees, as many as the designs reported, are
  // polished and reported, best first. Where a growth lands varies more
  // than any setting moves it: on the nine bench pairs over seeds 1-6, mean
  // IoU 0.814 for 2 growths of 8000, 0.804 for 3 of 5000 and 0.806 for 4 of
  // 4000 (with 15 root generations), against 0.788 for one of 10000. With
  // the ground's paper reaching past its hinges (search_space.h), 3 growths
  // of 8000 against 2: 0.865 against 0.855, 33 states under 0.85 against 40.
  // Once the seen objective left out the shape context (energy.h), an
  // evaluation took a third of the time: 8 growths against 3, 0.875
  // against 0.865, 27 states under 0.85 against 32, the tenth percentile
  // state 0.736 against 0.692, in about the time 3 took before.
  int restarts = 8;
  // The best screened ways refined side by side: first the new node's genes
  // alone, broadly, then all genes together, finely.
  int refine_candidates = 3;
  int new_node_population = 16;
  int new_node_generations = 10;
  double new_node_step = 0.15;
  int joint_population = 16;
  int joint_generations = 6;
  double joint_step = 0.03;
  // A node must pay for itself (paper to cut and glue, and search time): it
  // must save at least the larger of these, the second a share of the
  // energy of the tree without it. A share of 0.003 grew the trees further
  // and did worse: mean IoU 0.890 / 0.896 on seeds 1-2 against 0.895 / 0.898.
  double min_gain = 1e-3;
  double min_relative_gain = 0.01;
  // Each reported tree's last polish: every gene, small steps. Before the
  // alternatives were other growths (the best growth's tree with its last
  // node swapped), only the best tree was polished; polishing three costs
  // 1.5% more evaluations. On the nine bench pairs over seeds 1-6 the mean
  // IoU is 0.878 either way, with 23 states under 0.85 against 26.
  int polish_population = 24;
  int polish_generations = 20;
  double polish_step = 0.02;

  void validate() const;  // throws popup::Error naming the option and its range
};

// The paper preset's genetic algorithm (section 4.2.2; its strategy is
// native/src/search/paper_genetic_algorithm.h), with the published rates.
struct PaperGaOptions {
  int runs = 10;
  int generations = 50;
  int population = 1000;
  double crossover = 0.4;  // probability a pair of parents is crossed
  double mutation = 0.3;   // probability a child is mutated
  double mutation_step = 0.1;  // the normal step a mutation takes on each gene not frozen
  int levels = 1024;  // integer values per parameter
  // Good vertices frozen between runs (the paper's greedy acceleration).
  bool greedy_acceleration = true;

  void validate() const;  // throws popup::Error naming the option and its range
};

struct SolveOptions {
  Preset preset = Preset::Fast;
  std::uint64_t seed = 1;
  int max_mechanisms = 5;  // basic mechanisms (PM, VM, SM): 1..5
  int max_extended = 12;   // extended patches: 0..12
  // The page is an obstacle: nothing swings below the ground, which is glued
  // onto a book page. Off only for free-standing pieces.
  bool ground_collision = true;
  int threads = 0;            // 0: every core
  // Where the search's energy is evaluated: cuda on the GPU
  // (gpu_evaluation.h; fails, saying why, without CUDA or a device), cpu on
  // every core. Auto is the GPU for the paper preset where one can be used
  // (1.1 to 1.4 times the 16 cores beside an H100, native/cuda/NOTES.md) and
  // the CPU otherwise. The reported designs' energy is always the CPU's.
  Device device = Device::Auto;
  double time_limit_s = 0.0;  // 0: none
  int alternatives = 3;       // designs returned, ranked: 1..20
  PullTabOptions pull_tab;
  // Energy while searching: collisions on a coarse sampling, and the motion
  // checked at fewer pull angles than a design reported (BuildOptions).
  double search_raster_mm = 1.5;
  double search_collision_step_mm = 2.0;
  // The coarse sampling's bounds: a quick look, whatever the step (the
  // reported designs get the fine one).
  int search_collision_min_samples = 24;
  int search_collision_max_samples = 256;
  int search_constraint_samples = 61;
  // Energy of the designs reported.
  double final_raster_mm = 1.0;
  double final_collision_step_mm = 0.1;
  PaperGaOptions ga;
  FastGrowthOptions fast;
  // How far the fast preset may move the target picture from where
  // place_on_page put it, along each axis, so that the mechanism shows it
  // better: each growth is scored on one of target_shifts' placements, in
  // turn, and the design says where its picture went. 0 keeps it in place,
  // as the paper preset always does. On the nine bench pairs over seeds
  // 1-6, 6 mm against 0: mean IoU 0.898 against 0.895, the tenth
  // percentile state 0.791 against 0.773 and the worst 0.733 against 0.687
  // (penguin->bear's and heart->rose's weaker states gain 0.03, the
  // symmetric disk->triangle and square->triangle lose as much), 27 states
  // under 0.85 against 23. Half the growths centred did no better (0.898,
  // the tenth percentile 0.782).
  double target_shift_mm = 6.0;
  // How much the refined silhouette's IoU deficit weighs against the flip
  // term in the fast preset's objective (energy.h, Objective::Seen).
  // Measured on the nine bench pairs while the objective still had a shape
  // context term: 2.5 and 4 give the same mean IoU (0.79), and at 4 the
  // worst state's is 0.65 instead of 0.58; an earlier version of the
  // estimate did clearly worse at 1 than at 2.5. Six seeds of three
  // growths: 8 gives a mean of 0.858 against 0.865 at 4.
  double fast_seen_weight = 4.0;

  // Throws popup::Error naming the option and its allowed range.
  void validate() const;
  // The threads to work on: `threads`, or one per core.
  unsigned thread_count() const;
};

struct Solution {
  Configuration configuration;
  std::vector<double> genes;
  LinkageTree tree;
  EnergyTerms energy;
  Vec2 target_shift_mm = Vec2::Zero();  // where the design's target picture lies, from where it was given
};

struct SolveStats {
  long long evaluations = 0;  // energy evaluations run
  long long repeats = 0;      // designs scored as an identical one evaluated before (the GA's copies)
  double seconds = 0.0;
  int configurations = 0;  // configurations searched
  Device device = Device::Cpu;  // what evaluated the search
  bool cancelled = false;
  bool timed_out = false;
};

struct SolveResult {
  std::vector<Solution> solutions;  // best first
  SolveStats stats;
};

struct Progress {
  double fraction = 0.0;  // of the search, 0..1
  double best_energy = 0.0;
  long long evaluations = 0;
  double seconds = 0.0;
};
// Called at least twice a second from the calling thread; return false to
// cancel (the best designs so far are kept).
using ProgressCallback = std::function<bool(const Progress&)>;

// The energy the search ranks candidates by (coarse collision sampling), and
// the ranges of its genes.
EnergyOptions search_energy_options(const SolveOptions& options);
// The energy the reported designs are scored with (fine raster and collision sampling).
EnergyOptions final_energy_options(const SolveOptions& options);
SearchSpace search_space(const Pattern& source, const Pattern& target, const SolveOptions& options);
// The placements of the target picture the search scores its designs on,
// as shifts from where it was given: no shift first, then the shift along
// each axis either way and three diagonals, as many as there are growths.
// No shift alone for the paper preset or a shift of 0.
std::vector<Vec2> target_shifts(const SolveOptions& options);

SolveResult solve(const Pattern& source, const Pattern& target, const SolveOptions& options,
                  const ProgressCallback& progress = {});

}  // namespace popup
