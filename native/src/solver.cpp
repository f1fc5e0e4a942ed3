#include "popup/solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <thread>

#include "popup/error.h"
#include "popup/genetic_operators.h"
#include "popup/motion.h"
#include "popup/option_table.h"
#include "worker_pool.h"

namespace popup {

const char* to_string(Preset preset) { return preset == Preset::Fast ? "fast" : "paper"; }

Preset preset_from_string(const std::string& name) {
  if (name == "fast") return Preset::Fast;
  if (name == "paper") return Preset::Paper;
  throw Error("unknown preset '" + name + "' (expected fast or paper)");
}

void SolveOptions::validate() const {
  auto range = [](const char* name, double value, double lo, double hi) {
    if (!(value >= lo && value <= hi))
      throw Error(std::string(name) + " must be from " + std::to_string(static_cast<long long>(lo)) + " to " +
                  std::to_string(static_cast<long long>(hi)) + ", not " + std::to_string(value));
  };
  // The ranges the front ends offer are the ones accepted here.
  require_in_range("max_mechanisms", max_mechanisms);
  require_in_range("max_extended", max_extended);
  require_in_range("threads", threads);
  require_in_range("alternatives", alternatives);
  require_in_range("time_limit", time_limit_s);
  if (!(fast_seen_weight >= 0 && fast_seen_weight <= 100)) throw Error("the fast preset's seen weight must be within 0..100");
  range("the fast preset's root population", fast_root_population, 4, 10000);
  range("the search's constraint samples", search_constraint_samples, 3, 10000);
  range("GA runs", ga_runs, 1, 1000);
  range("GA generations", ga_generations, 1, 100000);
  range("GA population", ga_population, 2, 1000000);
  range("GA levels", ga_levels, 2, 1 << 20);
  if (!(ga_crossover >= 0 && ga_crossover <= 1) || !(ga_mutation >= 0 && ga_mutation <= 1))
    throw Error("GA crossover and mutation probabilities must be within 0..1");
  if (!(search_raster_mm > 0) || !(final_raster_mm > 0) || !(search_collision_step_mm > 0) ||
      !(final_collision_step_mm > 0))
    throw Error("raster resolutions and collision steps must be positive");
}

// The fast preset ranks by what a reader sees once refined; the paper's by
// its published energy.
static void set_objective(const SolveOptions& options, EnergyOptions& energy) {
  energy.objective = options.preset == Preset::Fast ? Objective::Seen : Objective::Published;
  energy.seen_weight = options.fast_seen_weight;
}

EnergyOptions search_energy_options(const SolveOptions& options) {
  EnergyOptions search;
  set_objective(options, search);
  search.raster_mm = options.search_raster_mm;
  search.collision.ground_collision = options.ground_collision;
  search.collision.max_step_mm = options.search_collision_step_mm;
  search.collision.min_samples = 24;
  search.collision.max_samples = 256;  // a coarse look; the reported designs get the fine one
  search.collision.require_step_bound = false;
  return search;
}

EnergyOptions final_energy_options(const SolveOptions& options) {
  EnergyOptions energy;
  set_objective(options, energy);
  energy.raster_mm = options.final_raster_mm;
  energy.collision.ground_collision = options.ground_collision;
  energy.collision.max_step_mm = options.final_collision_step_mm;
  return energy;
}

SearchSpace search_space(const Pattern& source, const Pattern& target, const SolveOptions& options) {
  SearchSpace space;
  space.pull_tab = options.pull_tab;
  double extent = 0.0;
  for (const Pattern* pattern : {&source, &target}) {
    Eigen::Vector4d box(1e300, 1e300, -1e300, -1e300);
    for (const ShapePart& part : pattern->parts_mm())
      for (const Vec2& v : part.outline)
        box << std::min(box[0], v.x()), std::min(box[1], v.y()), std::max(box[2], v.x()), std::max(box[3], v.y());
    extent = std::max({extent, box[2] - box[0], box[3] - box[1]});
  }
  space.size_mm = extent;
  return space;
}

namespace {

using Clock = std::chrono::steady_clock;

// Ranks: collision-free designs first, then colliding ones, then invalid.
struct Score {
  int tier = 2;
  double energy = kInvalidEnergy;
  bool operator<(const Score& o) const { return tier != o.tier ? tier < o.tier : energy < o.energy; }
};

// An evaluation cut short ranks with the colliding ones: it could not have
// beaten the bound it was given anyway.
Score score_of(const EnergyTerms& e) {
  if (!e.valid) return Score{};
  return Score{e.complete && e.collision_free ? 0 : 1, e.objective};
}

constexpr double kNoBound = 1e300;
// The paper GA's mutation: a normal step of this size on each gene.
constexpr double kMutationStep = 0.1;
// The fast search's last polish of a grown tree: every gene, small steps.
constexpr int kPolishPopulation = 24, kPolishGenerations = 20;

// The paper's energy terms of a design ranked by another objective.
EnergyTerms with_published_energy(const EnergyTerms& ranked, EnergyTerms published) {
  published.objective = ranked.objective;
  published.seen_iou[0] = ranked.seen_iou[0];
  published.seen_iou[1] = ranked.seen_iou[1];
  published.collision_free = ranked.collision_free;
  published.complete = ranked.complete;
  if (!ranked.collision_free) published.E += kCollisionPenalty;
  return published;
}

struct Cancelled {};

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

// A (mu + lambda) evolution strategy over the genes in `active`, starting
// from `start` (random where `randomise`), with a step size that widens on
// success and narrows on failure. It goes a generation at a time, so that
// several can share each batch of evaluations (small batches leave cores
// idle), each drawing on its own random stream.
class Evolution {
 public:
  Evolution(const Configuration& c, const Genes& start, std::vector<int> active, bool randomise, int lambda,
            int generations, double sigma, std::uint64_t seed)
      : configuration_(c), active_(std::move(active)), lambda_(lambda), mu_(std::max(2, lambda / 4)),
        generations_(generations), sigma_(sigma), rng_(seed) {
    for (int i = 0; i < lambda; ++i) {
      Genes g = start;
      if (randomise || i > 0)
        for (int k : active_) g[k] = randomise ? uniform() : std::clamp(g[k] + normal(sigma_), 0.0, 1.0);
      proposed_.push_back(std::move(g));
    }
  }

  const Configuration& configuration() const { return configuration_; }
  bool done() const { return proposed_.empty(); }
  // What to evaluate next, and the bound: a child only matters if it beats
  // the worst parent kept.
  const std::vector<Genes>& proposed() const { return proposed_; }
  double bound() const { return bound_; }

  // The scores of what was proposed; proposes the next generation, if any.
  void take(const std::vector<Score>& scores) {
    if (population_.empty()) {
      population_ = std::move(proposed_);
      scores_ = scores;
    } else {
      int improved = 0;
      for (size_t i = 0; i < scores.size(); ++i) improved += scores[i] < scores_[parent_of_[i]];
      sigma_ *= improved * 5 > static_cast<int>(scores.size()) ? 1.25 : 0.8;
      sigma_ = std::clamp(sigma_, 0.002, 0.5);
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
      if (uniform() < 0.3) {
        const Genes& other = parents[pick(parents.size())];
        for (int k : active_)
          if (uniform() < 0.5) g[k] = other[k];
      }
      for (int k : active_)
        if (uniform() < 0.5) g[k] = std::clamp(g[k] + normal(sigma_), 0.0, 1.0);
      proposed_.push_back(std::move(g));
      parent_of_.push_back(p);
    }
    const Score& worst = parent_scores.back();
    bound_ = worst.tier == 0 ? worst.energy : kNoBound;
    population_ = std::move(parents);
    scores_ = std::move(parent_scores);
  }

  Candidate best() const {
    const size_t i = static_cast<size_t>(std::min_element(scores_.begin(), scores_.end()) - scores_.begin());
    return Candidate{configuration_, population_[i], scores_[i]};
  }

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

class Search {
 public:
  Search(const Pattern& source, const Pattern& target, const SolveOptions& options, const ProgressCallback& progress)
      : options_(options), progress_(progress), start_(Clock::now()), rng_(options.seed) {
    const EnergyOptions search = search_energy_options(options);
    search_model_ = std::make_unique<EnergyModel>(source, target, search);
    final_model_ = std::make_unique<EnergyModel>(source, target, final_energy_options(options));
    if (search.objective != Objective::Published) {
      // The designs reported carry the paper's energy beside the objective
      // they were ranked by; the collisions were checked already.
      EnergyOptions published = final_energy_options(options);
      published.objective = Objective::Published;
      published.check_collisions = false;
      published_model_ = std::make_unique<EnergyModel>(source, target, published);
    }
    space_ = search_space(source, target, options);
    threads_ = options.threads > 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency());
    pool_ = std::make_unique<WorkerPool>(threads_);
    build_.constraint_samples = options.search_constraint_samples;
    // Auto takes the GPU only where it was measured faster (native/cuda/
    // NOTES.md, one H100 beside 16 cores): the paper preset's populations.
    // The fast preset's batches are too small to pay for the transfers.
    if (options.device == Device::Cuda) {
      gpu_ = std::make_unique<GpuEvaluator>(*search_model_);  // says why when there is no GPU
      if (search.objective != Objective::Published)
        throw Error("the GPU evaluates the published energy only: use --preset paper with --device cuda, "
                    "or --device cpu (or auto) for the fast preset");
    } else if (options.device == Device::Auto && options.preset == Preset::Paper &&
               gpu_unavailable_reason().empty()) {
      try {
        gpu_ = std::make_unique<GpuEvaluator>(*search_model_);
      } catch (const Error&) {
        // The device went away or is out of memory: the CPU does it all.
      }
    }
  }

  SolveResult run() {
    SolveResult result;
    try {
      if (options_.preset == Preset::Fast)
        run_fast();
      else
        run_paper();
    } catch (const Cancelled&) {
    }
    result.stats.cancelled = cancelled_;
    result.stats.timed_out = timed_out_;
    result.solutions = finalise();
    result.stats.evaluations = evaluations_;
    result.stats.repeats = repeats_;
    result.stats.configurations = static_cast<int>(archive_.size());
    result.stats.seconds = elapsed();
    result.stats.device = gpu_ ? Device::Cuda : Device::Cpu;
    return result;
  }

 private:
  SolveOptions options_;
  ProgressCallback progress_;
  Clock::time_point start_;
  std::mt19937_64 rng_;
  std::unique_ptr<EnergyModel> search_model_, final_model_, published_model_;
  std::unique_ptr<GpuEvaluator> gpu_;
  SearchSpace space_;
  BuildOptions build_;
  unsigned threads_ = 1;
  std::unique_ptr<WorkerPool> pool_;
  long long evaluations_ = 0;
  long long repeats_ = 0;  // designs scored as an identical one evaluated before
  long long budget_ = 1;   // designs planned to be scored so far
  double fraction_ = 0.0;
  bool cancelled_ = false, timed_out_ = false;
  // The best design of every configuration searched, and the best overall.
  std::map<std::string, Candidate> archive_;
  Candidate best_;

  double elapsed() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }
  double uniform() { return std::uniform_real_distribution<double>(0.0, 1.0)(rng_); }
  double normal(double sigma) { return std::normal_distribution<double>(0.0, sigma)(rng_); }
  size_t pick(size_t n) { return std::uniform_int_distribution<size_t>(0, n - 1)(rng_); }

  void note(const Configuration& c, const Genes& genes, const Score& s) {
    const std::string key = c.describe();
    auto it = archive_.find(key);
    if (it == archive_.end() || s < it->second.score) archive_[key] = Candidate{c, genes, s};
    if (best_.configuration.nodes.empty() || s < best_.score) best_ = Candidate{c, genes, s};
  }

  void report() {
    const double fraction_by_work = std::min(1.0, static_cast<double>(evaluations_ + repeats_) / static_cast<double>(budget_));
    const double fraction_by_time = options_.time_limit_s > 0 ? std::min(1.0, elapsed() / options_.time_limit_s) : 0.0;
    // The plan grows as the search goes (more configurations, a last polish):
    // never report going backwards.
    fraction_ = std::max({fraction_, fraction_by_work, fraction_by_time});
    if (progress_) {
      Progress p;
      p.fraction = fraction_;
      p.best_energy = best_.configuration.nodes.empty() ? kInvalidEnergy : best_.score.energy;
      p.evaluations = evaluations_;
      p.seconds = elapsed();
      if (!progress_(p)) {
        cancelled_ = true;
        throw Cancelled{};
      }
    }
    if (options_.time_limit_s > 0 && elapsed() > options_.time_limit_s) {
      timed_out_ = true;
      throw Cancelled{};
    }
  }

  Score evaluate_one(const Trial& trial) const {
    try {
      const Mechanism m = build_mechanism(decode(*trial.configuration, trial.genes, space_), build_);
      return score_of(search_model_->evaluate(m, trial.bound));
    } catch (const std::exception&) {
      // Invalid parameters (popup::Error) or a failure deep inside a
      // library: either way this candidate is out, and the search goes on.
      return Score{};
    }
  }

  // The GPU path: mechanisms built on every core, then the batch at once.
  void evaluate_on_gpu(const std::vector<Trial>& trials, size_t begin, size_t end, std::vector<Score>& scores) const {
    std::vector<std::optional<Mechanism>> built(end - begin);
    pool_->run(end - begin, [&](size_t k) {
      const Trial& t = trials[begin + k];
      try {
        built[k] = build_mechanism(decode(*t.configuration, t.genes, space_), build_);
      } catch (const std::exception&) {
        // Invalid parameters: evaluated as invalid below.
      }
    });
    std::vector<const Mechanism*> mechanisms;
    std::vector<double> bounds;
    for (size_t k = 0; k < built.size(); ++k) {
      mechanisms.push_back(built[k] ? &*built[k] : nullptr);
      bounds.push_back(trials[begin + k].bound);
    }
    const std::vector<EnergyTerms> terms = gpu_->evaluate(mechanisms, bounds, threads_);
    for (size_t i = begin; i < end; ++i) scores[i] = score_of(terms[i - begin]);
  }

  // Evaluates the trials on every core (or the GPU), in chunks small enough
  // to report progress and honour cancellation in time.
  std::vector<Score> evaluate(const std::vector<Trial>& trials) {
    std::vector<Score> scores(trials.size());
    // The GPU wants whole populations; a thousand take it well under a second.
    const size_t chunk = gpu_ ? 4096 : std::max<size_t>(8, 16 * threads_);
    for (size_t begin = 0; begin < trials.size(); begin += chunk) {
      const size_t end = std::min(trials.size(), begin + chunk);
      if (gpu_)
        evaluate_on_gpu(trials, begin, end, scores);
      else
        pool_->run(end - begin, [&](size_t k) { scores[begin + k] = evaluate_one(trials[begin + k]); });
      evaluations_ += static_cast<long long>(end - begin);
      for (size_t i = begin; i < end; ++i) note(*trials[i].configuration, trials[i].genes, scores[i]);
      report();
    }
    return scores;
  }

  std::vector<Score> evaluate(const Configuration& c, const std::vector<Genes>& batch) {
    std::vector<Trial> trials;
    for (const Genes& g : batch) trials.push_back(Trial{&c, g, kNoBound});
    return evaluate(trials);
  }

  // The GA's children are often exact copies of a parent (neither crossed
  // nor mutated: 42% at the published rates), so each distinct genome is
  // evaluated once and its score reused; the results are the same.
  std::vector<Score> evaluate_distinct(const Configuration& c, const std::vector<Genes>& population,
                                       std::map<Genes, Score>& known) {
    std::vector<Genes> fresh;
    std::set<Genes> queued;
    for (const Genes& g : population)
      if (!known.count(g) && queued.insert(g).second) fresh.push_back(g);
    const std::vector<Score> fresh_scores = evaluate(c, fresh);
    for (size_t i = 0; i < fresh.size(); ++i) known.emplace(fresh[i], fresh_scores[i]);
    repeats_ += static_cast<long long>(population.size() - fresh.size());
    std::vector<Score> scores;
    scores.reserve(population.size());
    for (const Genes& g : population) scores.push_back(known.at(g));
    return scores;
  }

  Genes random_genes(int n) {
    Genes g(static_cast<size_t>(n));
    for (double& x : g) x = uniform();
    return g;
  }

  Evolution evolution(const Configuration& c, const Genes& start, const std::vector<int>& active, bool randomise,
                      int lambda, int generations, double sigma) {
    return Evolution(c, start, active, randomise, lambda, generations, sigma, rng_());
  }

  // Runs the evolutions side by side: each generation of all of them is one batch.
  std::vector<Candidate> evolve_together(std::vector<Evolution> evolutions) {
    for (;;) {
      std::vector<Trial> trials;
      std::vector<size_t> first;  // each evolution's first trial
      for (const Evolution& e : evolutions) {
        first.push_back(trials.size());
        for (const Genes& g : e.proposed()) trials.push_back(Trial{&e.configuration(), g, e.bound()});
      }
      first.push_back(trials.size());
      if (trials.empty()) break;
      const std::vector<Score> scores = evaluate(trials);
      for (size_t k = 0; k < evolutions.size(); ++k)
        if (!evolutions[k].done())
          evolutions[k].take(std::vector<Score>(scores.begin() + static_cast<long>(first[k]),
                                                scores.begin() + static_cast<long>(first[k + 1])));
    }
    std::vector<Candidate> best;
    for (const Evolution& e : evolutions) best.push_back(e.best());
    return best;
  }

  Candidate evolve(const Configuration& c, const Genes& start, const std::vector<int>& active, bool randomise,
                   int lambda, int generations, double sigma) {
    std::vector<Evolution> one;
    one.push_back(evolution(c, start, active, randomise, lambda, generations, sigma));
    return evolve_together(std::move(one)).front();
  }

  static std::vector<int> all_genes(const Configuration& c) {
    std::vector<int> k(static_cast<size_t>(c.gene_count()));
    for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<int>(i);
    return k;
  }

  void run_fast() {
    budget_ = options_.fast_evaluation_budget;
    std::vector<Evolution> roots;
    for (NodeType type : {NodeType::PM, NodeType::VM}) {
      Configuration c;
      c.nodes.push_back(NodeSpec{type, -1, LinkageKind::Root, 0, 0, 0, false, 0});
      roots.push_back(evolution(c, Genes(static_cast<size_t>(c.gene_count()), 0.5), all_genes(c), true,
                                options_.fast_root_population, options_.fast_root_generations, 0.15));
    }
    // The root that scores best alone grows. Growing the second best too,
    // each on half the budget, did worse on the bench pairs (mean IoU 0.776
    // against 0.785), and on twice the budget barely better (0.789).
    Candidate root;
    for (const Candidate& found : evolve_together(std::move(roots)))
      if (root.configuration.nodes.empty() || found.score < root.score) root = found;
    grow(root);
  }

  // Grows a tree from `current` one node at a time while a node pays for
  // itself and the budget lasts, then polishes it.
  void grow(Candidate current) {
    current = evolve(current.configuration, current.genes, all_genes(current.configuration), false, 24, 12, 0.05);
    // Grow while there is budget left (counted, not timed: same seed, same design).
    while (evaluations_ < options_.fast_evaluation_budget) {
      const std::vector<Configuration> options =
          expansions(current.configuration, options_.max_mechanisms, options_.max_extended, 6);
      if (options.empty()) break;
      // Screen every way of growing the tree by one node on a few random
      // placements, all in one batch. Growing only matters where it beats
      // the tree as it is.
      const size_t samples = static_cast<size_t>(options_.fast_screen_samples);
      const double to_beat = current.score.tier == 0 ? current.score.energy : kNoBound;
      std::vector<Trial> trials;
      for (const Configuration& c : options)
        for (size_t s = 0; s < samples; ++s) {
          Genes g = current.genes;
          const Genes extra = random_genes(gene_count(c.nodes.back()));
          g.insert(g.end(), extra.begin(), extra.end());
          trials.push_back(Trial{&c, std::move(g), to_beat});
        }
      const std::vector<Score> scores = evaluate(trials);
      std::vector<Candidate> screened;
      for (size_t o = 0; o < options.size(); ++o) {
        const auto first = scores.begin() + static_cast<long>(o * samples);
        const size_t best = static_cast<size_t>(std::min_element(first, first + static_cast<long>(samples)) - scores.begin());
        screened.push_back(Candidate{options[o], trials[best].genes, scores[best]});
      }
      std::stable_sort(screened.begin(), screened.end(),
                       [](const Candidate& a, const Candidate& b) { return a.score < b.score; });
      // The most promising refined side by side: the new node's genes first, then all.
      std::vector<Evolution> new_genes, all;
      for (int i = 0; i < options_.fast_refine_candidates && i < static_cast<int>(screened.size()); ++i) {
        const Candidate& s = screened[i];
        if (s.score.tier == 2) break;
        std::vector<int> fresh;
        const int first = s.configuration.gene_count() - gene_count(s.configuration.nodes.back());
        for (int k = first; k < s.configuration.gene_count(); ++k) fresh.push_back(k);
        new_genes.push_back(evolution(s.configuration, s.genes, fresh, false, 16, 10, 0.15));
      }
      for (const Candidate& r : evolve_together(std::move(new_genes)))
        all.push_back(evolution(r.configuration, r.genes, all_genes(r.configuration), false, 16, 6, 0.03));
      Candidate grown;
      for (const Candidate& r : evolve_together(std::move(all)))
        if (grown.configuration.nodes.empty() || r.score < grown.score) grown = r;
      // A node must pay for itself: paper to cut and glue, and search time.
      const double worth = std::max(options_.fast_min_gain, 0.01 * current.score.energy);
      if (grown.configuration.nodes.empty() ||
          !(grown.score.tier <= current.score.tier && grown.score.energy < current.score.energy - worth))
        break;
      current = grown;
    }
    budget_ = evaluations_ + kPolishPopulation * kPolishGenerations;
    evolve(current.configuration, current.genes, all_genes(current.configuration), false, kPolishPopulation,
           kPolishGenerations, 0.02);
  }

  void run_paper() {
    // Every configuration, smallest first.
    std::vector<Configuration> queue;
    for (NodeType type : {NodeType::PM, NodeType::VM}) {
      Configuration c;
      c.nodes.push_back(NodeSpec{type, -1, LinkageKind::Root, 0, 0, 0, false, 0});
      queue.push_back(c);
    }
    std::set<std::string> seen;
    budget_ = static_cast<long long>(options_.ga_runs) * options_.ga_generations * options_.ga_population * 2;
    const long long per_configuration =
        static_cast<long long>(options_.ga_runs) * options_.ga_generations * options_.ga_population;
    for (size_t i = 0; i < queue.size(); ++i) {
      const Configuration c = queue[i];
      if (!seen.insert(c.describe()).second) continue;
      genetic_algorithm(c);
      for (Configuration& next : expansions(c, options_.max_mechanisms, options_.max_extended, 6))
        queue.push_back(std::move(next));
      budget_ = per_configuration * static_cast<long long>(queue.size());
    }
  }

  // The paper's GA on integer genes, with good vertices frozen between runs.
  void genetic_algorithm(const Configuration& c) {
    const int n = c.gene_count();
    const int levels = options_.ga_levels;
    std::vector<bool> frozen(static_cast<size_t>(n), false);
    Candidate best;
    for (int run = 0; run < options_.ga_runs; ++run) {
      std::map<Genes, Score> known;  // every genome of this run evaluated so far
      std::vector<Genes> population;
      for (int i = 0; i < options_.ga_population; ++i) {
        Genes g = random_genes(n);
        for (int k = 0; k < n; ++k) g[k] = frozen[k] && !best.genes.empty() ? best.genes[k] : quantise(g[k], levels);
        population.push_back(std::move(g));
      }
      std::vector<Score> scores = evaluate_distinct(c, population, known);
      for (int generation = 1; generation < options_.ga_generations; ++generation) {
        auto better = [&](size_t a, size_t b) { return scores[a] < scores[b]; };
        std::vector<Genes> next;
        while (static_cast<int>(next.size()) < options_.ga_population) {
          Genes x = population[tournament(population.size(), rng_, better)];
          Genes y = population[tournament(population.size(), rng_, better)];
          if (uniform() < options_.ga_crossover) single_point_crossover(x, y, rng_);
          for (Genes* g : {&x, &y}) {
            if (uniform() < options_.ga_mutation) mutate(*g, frozen, kMutationStep, levels, rng_);
            next.push_back(std::move(*g));
          }
        }
        next.resize(static_cast<size_t>(options_.ga_population));
        population = std::move(next);
        scores = evaluate_distinct(c, population, known);
      }
      const size_t i = static_cast<size_t>(std::min_element(scores.begin(), scores.end()) - scores.begin());
      if (best.genes.empty() || scores[i] < best.score) best = Candidate{c, population[i], scores[i]};
      if (options_.greedy_acceleration && best.score.tier == 0) freeze_good_vertices(c, best.genes, frozen);
    }
  }

  // Section 4.2.2: a vertex is good when it lies on a pattern boundary in
  // one state and, in the other, on that pattern's boundary or inside it
  // (patches that flip) or hidden under other patches (patches that do
  // not). The genes that place good vertices are frozen.
  void freeze_good_vertices(const Configuration& c, const Genes& genes, std::vector<bool>& frozen) const {
    LinkageTree tree;
    Mechanism m;
    try {
      tree = decode(c, genes, space_);
      m = build_mechanism(tree, build_);
    } catch (const Error&) {
      return;
    }
    const EnergyModel& model = *search_model_;
    const double tol = 1.5 * model.options().raster_mm;
    const FlatLayout end_layout = flat_layout(m, FlatState::Transformed);
    const VisibilityRaster end_view = visibility(end_layout, model.options().raster_mm, model.grid_bounds());
    const std::vector<Pose> end = body_poses(m, 1.0);
    auto good = [&](const Vec2& v, int patch) {
      const Vec3 q3 = end[m.patches[patch].body] * lift(v);
      const Vec2 q(q3.x(), q3.y());
      const bool flips = end_layout.face[patch] < 0;
      const bool edge0 = model.boundary_distance(0, v) <= tol;
      const bool edge1 = model.boundary_distance(1, q) <= tol;
      if (flips) return (edge0 && (edge1 || model.inside(1, q))) || (edge1 && model.inside(0, v));
      const int col = static_cast<int>((q.x() - end_view.origin_mm.x()) / end_view.mm_per_px);
      const int row = static_cast<int>((end_view.origin_mm.y() - q.y()) / end_view.mm_per_px);
      const bool hidden = col >= 0 && row >= 0 && col < end_view.width && row < end_view.height &&
                          end_view.at(col, row) != patch && end_view.at(col, row) >= 0;
      return edge0 && hidden;
    };
    const std::vector<int> offsets = c.gene_offsets();
    for (size_t i = 0; i < c.nodes.size(); ++i) {
      const NodeSpec& spec = c.nodes[i];
      if (spec.type == NodeType::EP) {
        for (int v = 0; v < spec.ep_vertices; ++v) {
          int patch = -1;
          for (const Patch& p : m.patches)
            if (p.node == static_cast<int>(i)) patch = p.id;
          const std::vector<double>& params = tree.nodes[i].parameters;
          if (patch >= 0 && good(Vec2(params[2 * v], params[2 * v + 1]), patch))
            frozen[offsets[i] + 2 * v] = frozen[offsets[i] + 2 * v + 1] = true;
        }
        continue;
      }
      if (spec.type == NodeType::SM) continue;
      // Hinge segment genes start after the line genes of each kind of node.
      const int first = spec.parent < 0 ? (spec.type == NodeType::PM ? 4 : 5) : (spec.type == NodeType::PM ? 2 : 3);
      for (const Hinge& h : m.hinges) {
        if (h.node != static_cast<int>(i) || h.index == 0) continue;
        if (good(h.line[0], h.patches[0]) && good(h.line[1], h.patches[0])) {
          const int k = offsets[i] + first + 2 * (h.index - 1);
          frozen[k] = frozen[k + 1] = true;
        }
      }
    }
  }

  // The designs reported: the best of the distinct configurations, with the
  // real energy (full motion checks, fine collision sampling).
  std::vector<Solution> finalise() {
    std::vector<Candidate> ranked;
    for (const auto& entry : archive_)
      if (entry.second.score.tier < 2) ranked.push_back(entry.second);
    std::stable_sort(ranked.begin(), ranked.end(), [](const Candidate& a, const Candidate& b) { return a.score < b.score; });
    // Designs that fail the full checks drop out; look a little further down
    // the ranking for enough that pass.
    const size_t wanted = static_cast<size_t>(std::max(2 * options_.alternatives, 4));
    ranked.resize(std::min(ranked.size(), 4 * wanted));
    std::vector<std::optional<Solution>> checked(ranked.size());
    // A few at a time on every core, reporting in between; a cancel stops
    // here once at least one design has its real energy.
    for (size_t begin = 0; begin < ranked.size(); begin += threads_) {
      if (static_cast<size_t>(std::count_if(checked.begin(), checked.end(), [](const auto& c) { return c.has_value(); })) >= wanted)
        break;
      const size_t end = std::min(ranked.size(), begin + threads_);
      pool_->run(end - begin, [&](size_t k) {
          const size_t i = begin + k;
          Solution s;
          s.configuration = ranked[i].configuration;
          s.genes = ranked[i].genes;
          try {
            s.tree = decode(s.configuration, s.genes, space_);
            const Mechanism m = build_mechanism(s.tree);
            s.energy = final_model_->evaluate(m);
            if (published_model_) s.energy = with_published_energy(s.energy, published_model_->evaluate(m));
            checked[i] = std::move(s);
          } catch (const std::exception&) {
          }
        });
      const bool have_one = std::any_of(checked.begin(), checked.begin() + static_cast<long>(end),
                                        [](const auto& c) { return c.has_value(); });
      if (progress_ && !cancelled_) {
        Progress p;
        p.fraction = 1.0;
        p.best_energy = best_.score.energy;
        p.evaluations = evaluations_;
        p.seconds = elapsed();
        if (!progress_(p)) cancelled_ = true;
      }
      if (cancelled_ && have_one) break;
    }
    std::vector<Solution> out;
    for (auto& c : checked)
      if (c) out.push_back(std::move(*c));
    std::stable_sort(out.begin(), out.end(),
                     [](const Solution& a, const Solution& b) { return score_of(a.energy) < score_of(b.energy); });
    if (static_cast<int>(out.size()) > options_.alternatives) out.resize(static_cast<size_t>(options_.alternatives));
    return out;
  }
};

}  // namespace

SolveResult solve(const Pattern& source, const Pattern& target, const SolveOptions& options,
                  const ProgressCallback& progress) {
  options.validate();
  return Search(source, target, options, progress).run();
}

}  // namespace popup
