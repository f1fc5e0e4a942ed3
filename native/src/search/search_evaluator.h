// The search's evaluator: the strategies (fast_growth.h,
// paper_genetic_algorithm.h) hand it batches of designs as genes and get
// their scores back. It builds and scores them on every core or the GPU, in
// chunks small enough to report progress and honour a cancel or the time
// limit in time, counts what was spent against the strategy's plan, and
// keeps the best design of every configuration met (what solve reports).
//
// A design's score is a pure function of its genes, and the scores come back
// in the order asked, so that the thread count and the device do not change
// what a strategy does next.
#pragma once

#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "popup/energy.h"
#include "popup/genetic_operators.h"
#include "popup/gpu_evaluation.h"
#include "popup/mechanism.h"
#include "popup/search_space.h"
#include "popup/solver.h"
#include "worker_pool.h"

namespace popup {

// The energy a design must beat when nothing bounds it.
constexpr double kNoBound = 1e300;

// Ranks: collision-free designs first, then colliding ones, then invalid.
struct Score {
  int tier = 2;
  double energy = kInvalidEnergy;
  bool operator<(const Score& o) const { return tier != o.tier ? tier < o.tier : energy < o.energy; }
};

// An evaluation cut short ranks with the colliding ones: it could not have
// beaten the bound it was given anyway.
Score score_of(const EnergyTerms& e);

struct Candidate {
  Configuration configuration;
  Genes genes;
  Score score;
};

// A design to evaluate, and the energy it must beat to matter (its
// evaluation stops early otherwise).
struct Trial {
  const Configuration* configuration = nullptr;
  Genes genes;
  double bound = kNoBound;
};

// Thrown out of a strategy when the caller cancelled or the time ran out;
// the best designs so far are kept.
struct SearchStopped {};

struct EvaluatorOptions {
  unsigned threads = 1;
  // Device::Auto takes the GPU only where `gpu_when_auto` (the paper
  // preset's populations: native/cuda/NOTES.md measured it faster there;
  // the fast preset's batches are too small to pay for the transfers).
  Device device = Device::Auto;
  bool gpu_when_auto = false;
  double time_limit_s = 0.0;  // 0: none
  BuildOptions build;         // how the search builds each design
  // Chunks between progress reports: the GPU wants whole populations (a
  // thousand take it well under a second); the CPU's chunks keep every
  // core busy and still report often.
  size_t gpu_chunk = 4096;
  size_t cpu_chunk_per_thread = 16;
  size_t min_cpu_chunk = 8;
};

class Evaluator {
 public:
  // One energy model per placement of the target picture
  // (Configuration::placement). Throws popup::Error when the GPU was asked
  // for and cannot be used (it takes one placement only). The time limit
  // and the seconds reported count from `started`.
  Evaluator(std::vector<const EnergyModel*> models, const SearchSpace& space, const EvaluatorOptions& options,
            const ProgressCallback& progress, std::chrono::steady_clock::time_point started);

  // The scores of the trials, in their order. Throws SearchStopped.
  std::vector<Score> evaluate(const std::vector<Trial>& trials);
  // Unbounded trials of one configuration.
  std::vector<Score> evaluate(const Configuration& c, const std::vector<Genes>& batch);
  // Each distinct genome of `population` not in `known` evaluated once; the
  // others scored from `known` (and counted as repeats). The GA's children
  // are often exact copies of a parent (neither crossed nor mutated: 42% at
  // the published rates), and the results are the same.
  std::vector<Score> evaluate_distinct(const Configuration& c, const std::vector<Genes>& population,
                                       std::map<Genes, Score>& known);

  // How many designs the strategy plans to score in all so far: the
  // progress reported is the share spent (never going backwards).
  void plan(long long designs) { planned_ = designs; }
  long long evaluations() const { return evaluations_; }
  long long repeats() const { return repeats_; }

  // Reports the search done, without stopping it (a cancel is noted).
  void report_done();
  bool cancelled() const { return cancelled_; }
  bool timed_out() const { return timed_out_; }
  double elapsed() const;

  // The best design of every configuration evaluated, by description, and the best overall.
  const std::map<std::string, Candidate>& archive() const { return archive_; }
  const Candidate& best() const { return best_; }
  // The designs a strategy puts forward to be reported ahead of the
  // archive's best. The archive keeps one design per configuration, and its
  // best few are the winning tree with its last node swapped; the fast
  // preset puts forward its growths' trees instead, so that the
  // alternatives are designs of their own.
  void set_finalists(std::vector<Candidate> finalists) { finalists_ = std::move(finalists); }
  const std::vector<Candidate>& finalists() const { return finalists_; }

  const EnergyModel& model(int placement) const { return *models_[static_cast<size_t>(placement)]; }
  int placements() const { return static_cast<int>(models_.size()); }
  const SearchSpace& space() const { return space_; }
  const BuildOptions& build_options() const { return options_.build; }
  WorkerPool& pool() { return *pool_; }
  unsigned threads() const { return options_.threads; }
  bool on_gpu() const { return gpu_ != nullptr; }

 private:
  using Clock = std::chrono::steady_clock;

  std::vector<const EnergyModel*> models_;
  const SearchSpace& space_;
  EvaluatorOptions options_;
  ProgressCallback progress_;
  Clock::time_point start_;
  std::unique_ptr<WorkerPool> pool_;
  std::unique_ptr<GpuEvaluator> gpu_;
  long long evaluations_ = 0;
  long long repeats_ = 0;  // designs scored as an identical one evaluated before
  long long planned_ = 1;
  double fraction_ = 0.0;
  bool cancelled_ = false, timed_out_ = false;
  std::map<std::string, Candidate> archive_;
  Candidate best_;
  std::vector<Candidate> finalists_;

  Score evaluate_one(const Trial& trial) const;
  void evaluate_on_gpu(const std::vector<Trial>& trials, size_t begin, size_t end, std::vector<Score>& scores);
  void note(const Configuration& c, const Genes& genes, const Score& s);
  void report();
};

}  // namespace popup
