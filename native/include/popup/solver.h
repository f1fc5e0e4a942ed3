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
// few random placements and only the most promising refined by an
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
  int search_constraint_samples = 61;
  // Energy of the designs reported.
  double final_raster_mm = 1.0;
  double final_collision_step_mm = 0.1;
  // The paper's GA.
  int ga_runs = 10;
  int ga_generations = 50;
  int ga_population = 1000;
  double ga_crossover = 0.4;
  double ga_mutation = 0.3;
  int ga_levels = 1024;  // integer values per parameter
  bool greedy_acceleration = true;
  // The fast search's effort.
  int fast_root_population = 48;
  int fast_root_generations = 30;
  int fast_screen_samples = 10;
  long long fast_evaluation_budget = 10000;  // growth stops once this many are spent
  int fast_refine_candidates = 3;
  double fast_min_gain = 1e-3;  // the least energy a new node must save
  // How much the refined silhouette's IoU deficit weighs against the shape
  // context in the fast preset's objective (energy.h, Objective::Seen).
  // Measured on the nine bench pairs: 2.5 and 4 give the same mean IoU
  // (0.79), and at 4 the worst state's is 0.65 instead of 0.58; an earlier
  // version of the estimate did clearly worse at 1 than at 2.5.
  double fast_seen_weight = 4.0;

  // Throws popup::Error naming the option and its allowed range.
  void validate() const;
};

struct Solution {
  Configuration configuration;
  std::vector<double> genes;
  LinkageTree tree;
  EnergyTerms energy;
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

SolveResult solve(const Pattern& source, const Pattern& target, const SolveOptions& options,
                  const ProgressCallback& progress = {});

}  // namespace popup
