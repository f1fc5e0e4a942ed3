#include "popup/solver.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <thread>
#include <utility>

#include "fast_growth.h"
#include "paper_genetic_algorithm.h"
#include "popup/error.h"
#include "popup/option_table.h"
#include "search_evaluator.h"

namespace popup {

const char* to_string(Preset preset) { return preset == Preset::Fast ? "fast" : "paper"; }

Preset preset_from_string(const std::string& name) {
  if (name == "fast") return Preset::Fast;
  if (name == "paper") return Preset::Paper;
  throw Error("unknown preset '" + name + "' (expected fast or paper)");
}

namespace {

void require_range(const char* name, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi))
    throw Error(std::string(name) + " must be from " + std::to_string(static_cast<long long>(lo)) + " to " +
                std::to_string(static_cast<long long>(hi)) + ", not " + std::to_string(value));
}

void require_step(const char* name, double step) {
  if (!(step > 0 && step <= 1)) throw Error(std::string(name) + " must be within (0, 1], not " + std::to_string(step));
}

}  // namespace

void FastGrowthOptions::validate() const {
  require_range("the fast preset's root population", root_population, 4, 10000);
  require_range("the fast preset's root generations", root_generations, 1, 100000);
  require_range("the fast preset's settling population", settle_population, 2, 10000);
  require_range("the fast preset's settling generations", settle_generations, 1, 100000);
  require_range("the fast preset's screen samples", screen_samples, 1, 10000);
  require_range("the fast preset's aimed samples", aimed_samples, 0, screen_samples);
  require_range("the fast preset's restarts", restarts, 1, 1000);
  require_range("the fast preset's evaluation budget", static_cast<double>(evaluation_budget), 0, 1e12);
  require_range("the fast preset's refined candidates", refine_candidates, 0, 10000);
  require_range("the fast preset's new-node population", new_node_population, 2, 10000);
  require_range("the fast preset's new-node generations", new_node_generations, 1, 100000);
  require_range("the fast preset's joint population", joint_population, 2, 10000);
  require_range("the fast preset's joint generations", joint_generations, 1, 100000);
  require_range("the fast preset's polish population", polish_population, 2, 10000);
  require_range("the fast preset's polish generations", polish_generations, 1, 100000);
  for (const auto& [name, step] : {std::pair{"the fast preset's root step", root_step},
                                   std::pair{"the fast preset's settling step", settle_step},
                                   std::pair{"the fast preset's new-node step", new_node_step},
                                   std::pair{"the fast preset's joint step", joint_step},
                                   std::pair{"the fast preset's polish step", polish_step}})
    require_step(name, step);
  if (!(min_gain >= 0) || !(min_relative_gain >= 0 && min_relative_gain < 1))
    throw Error("the fast preset's least gain must be at least 0, and its share below 1");
}

void PaperGaOptions::validate() const {
  require_range("GA runs", runs, 1, 1000);
  require_range("GA generations", generations, 1, 100000);
  require_range("GA population", population, 2, 1000000);
  require_range("GA levels", levels, 2, 1 << 20);
  if (!(crossover >= 0 && crossover <= 1) || !(mutation >= 0 && mutation <= 1))
    throw Error("GA crossover and mutation probabilities must be within 0..1");
  require_step("the GA's mutation step", mutation_step);
}

void SolveOptions::validate() const {
  // The ranges the front ends offer are the ones accepted here.
  require_in_range("max_mechanisms", max_mechanisms);
  require_in_range("max_extended", max_extended);
  require_in_range("threads", threads);
  require_in_range("alternatives", alternatives);
  require_in_range("time_limit", time_limit_s);
  require_in_range("target_shift", target_shift_mm);
  if (!(fast_seen_weight >= 0 && fast_seen_weight <= 100)) throw Error("the fast preset's seen weight must be within 0..100");
  fast.validate();
  require_range("the search's constraint samples", search_constraint_samples, 3, 10000);
  require_range("the search's least collision samples", search_collision_min_samples, 2, 1000000);
  require_range("the search's most collision samples", search_collision_max_samples, search_collision_min_samples,
                1000000);
  ga.validate();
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
  search.collision.min_samples = options.search_collision_min_samples;
  search.collision.max_samples = options.search_collision_max_samples;
  search.collision.require_step_bound = false;
  return search;
}

unsigned SolveOptions::thread_count() const {
  return threads > 0 ? static_cast<unsigned>(threads) : std::max(1u, std::thread::hardware_concurrency());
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

std::vector<Vec2> target_shifts(const SolveOptions& options) {
  const double d = options.target_shift_mm;
  if (options.preset != Preset::Fast || d == 0.0) return {Vec2::Zero()};
  const std::vector<Vec2> all = {Vec2(0, 0),  Vec2(d, 0),  Vec2(-d, 0), Vec2(0, d),
                                 Vec2(0, -d), Vec2(d, d), Vec2(-d, -d), Vec2(d, -d)};
  return std::vector<Vec2>(all.begin(), all.begin() + std::min<long>(static_cast<long>(all.size()), options.fast.restarts));
}

namespace {

// The designs reported: enough candidates checked that the wanted ones
// survive the full checks, at least kLeastChecked, and looked for among the
// best kRankedPerWanted times as many configurations.
constexpr int kCheckedPerAlternative = 2, kLeastChecked = 4;
constexpr size_t kRankedPerWanted = 4;

// The paper's energy terms of a design ranked by another objective.
EnergyTerms with_published_energy(const EnergyTerms& ranked, EnergyTerms published) {
  published.objective = ranked.objective;
  published.seen_iou[0] = ranked.seen_iou[0];
  published.seen_iou[1] = ranked.seen_iou[1];
  published.seen_flip = ranked.seen_flip;
  published.collision_free = ranked.collision_free;
  published.complete = ranked.complete;
  if (!ranked.collision_free) published.E += kCollisionPenalty;
  return published;
}

EvaluatorOptions evaluator_options(const SolveOptions& options) {
  EvaluatorOptions e;
  e.threads = options.thread_count();
  e.device = options.device;
  e.gpu_when_auto = options.preset == Preset::Paper;
  e.time_limit_s = options.time_limit_s;
  e.build.constraint_samples = options.search_constraint_samples;
  return e;
}

// The energy models of one placement of the target picture.
struct PlacedModels {
  Vec2 shift;
  std::unique_ptr<EnergyModel> search, final, published;
};

std::vector<PlacedModels> placed_models(const Pattern& source, const Pattern& target, const SolveOptions& options) {
  std::vector<PlacedModels> placed;
  for (const Vec2& shift : target_shifts(options)) {
    Pattern moved = target;
    moved.placement.origin_mm += shift;
    PlacedModels m;
    m.shift = shift;
    m.search = std::make_unique<EnergyModel>(source, moved, search_energy_options(options));
    m.final = std::make_unique<EnergyModel>(source, moved, final_energy_options(options));
    if (m.search->options().objective != Objective::Published) {
      // The designs reported carry the paper's energy beside the objective
      // they were ranked by; the collisions were checked already.
      EnergyOptions published = final_energy_options(options);
      published.objective = Objective::Published;
      published.check_collisions = false;
      m.published = std::make_unique<EnergyModel>(source, moved, published);
    }
    placed.push_back(std::move(m));
  }
  return placed;
}

std::vector<const EnergyModel*> search_models(const std::vector<PlacedModels>& placed) {
  std::vector<const EnergyModel*> models;
  for (const PlacedModels& m : placed) models.push_back(m.search.get());
  return models;
}

// One solve: the energy models, the evaluator, the preset's strategy, then
// the designs reported.
class Search {
 public:
  Search(const Pattern& source, const Pattern& target, const SolveOptions& options, const ProgressCallback& progress)
      : options_(options),
        started_(std::chrono::steady_clock::now()),
        placed_(placed_models(source, target, options)),
        space_(search_space(source, target, options)),
        evaluator_(search_models(placed_), space_, evaluator_options(options), progress, started_) {}

  SolveResult run() {
    SolveResult result;
    try {
      if (options_.preset == Preset::Fast)
        FastGrowth(evaluator_, options_.fast, options_.max_mechanisms, options_.max_extended, options_.alternatives,
                   options_.seed)
            .run();
      else
        PaperGeneticAlgorithm(evaluator_, options_.ga, options_.max_mechanisms, options_.max_extended, options_.seed)
            .run();
    } catch (const SearchStopped&) {
    }
    result.stats.cancelled = evaluator_.cancelled();
    result.stats.timed_out = evaluator_.timed_out();
    result.solutions = finalise();
    result.stats.evaluations = evaluator_.evaluations();
    result.stats.repeats = evaluator_.repeats();
    result.stats.configurations = static_cast<int>(evaluator_.archive().size());
    result.stats.seconds = evaluator_.elapsed();
    result.stats.device = evaluator_.on_gpu() ? Device::Cuda : Device::Cpu;
    return result;
  }

 private:
  SolveOptions options_;
  // The time limit counts from here: building the energy models is part of the search.
  std::chrono::steady_clock::time_point started_;
  std::vector<PlacedModels> placed_;  // by Configuration::placement
  SearchSpace space_;
  Evaluator evaluator_;

  // The designs reported: the strategy's finalists, then the best of the
  // other configurations, with the real energy (full motion checks, fine
  // collision sampling).
  std::vector<Solution> finalise() {
    const unsigned threads = evaluator_.threads();
    std::vector<Candidate> ranked, archived;
    for (const Candidate& c : evaluator_.finalists())
      if (c.score.tier < 2) ranked.push_back(c);
    const size_t finalists = ranked.size();
    for (const auto& entry : evaluator_.archive())
      if (entry.second.score.tier < 2) archived.push_back(entry.second);
    std::stable_sort(archived.begin(), archived.end(), [](const Candidate& a, const Candidate& b) { return a.score < b.score; });
    for (const Candidate& c : archived)
      if (std::none_of(ranked.begin(), ranked.end(), [&](const Candidate& f) {
            return f.genes == c.genes && f.configuration.placement == c.configuration.placement;
          }))
        ranked.push_back(c);
    // Designs that fail the full checks drop out; look a little further down
    // the ranking for enough that pass.
    const size_t wanted = static_cast<size_t>(std::max(kCheckedPerAlternative * options_.alternatives, kLeastChecked));
    ranked.resize(std::min(ranked.size(), kRankedPerWanted * wanted));
    std::vector<std::optional<Solution>> checked(ranked.size());
    // A few at a time on every core, reporting in between; a cancel stops
    // here once at least one design has its real energy.
    for (size_t begin = 0; begin < ranked.size(); begin += threads) {
      if (static_cast<size_t>(std::count_if(checked.begin(), checked.end(), [](const auto& c) { return c.has_value(); })) >= wanted)
        break;
      const size_t end = std::min(ranked.size(), begin + threads);
      evaluator_.pool().run(end - begin, [&](size_t k) {
          const size_t i = begin + k;
          Solution s;
          s.configuration = ranked[i].configuration;
          s.genes = ranked[i].genes;
          const PlacedModels& placed = placed_[static_cast<size_t>(s.configuration.placement)];
          s.target_shift_mm = placed.shift;
          try {
            s.tree = decode(s.configuration, s.genes, space_);
            const Mechanism m = build_mechanism(s.tree);
            s.energy = placed.final->evaluate(m);
            if (placed.published) s.energy = with_published_energy(s.energy, placed.published->evaluate(m));
            checked[i] = std::move(s);
          } catch (const std::exception&) {
          }
        });
      const bool have_one = std::any_of(checked.begin(), checked.begin() + static_cast<long>(end),
                                        [](const auto& c) { return c.has_value(); });
      evaluator_.report_done();
      if (evaluator_.cancelled() && have_one) break;
    }
    // Collision-free designs first; among them the finalists, then the
    // others, each part by its real energy.
    std::vector<std::pair<bool, Solution>> done;  // (not a finalist, the design)
    for (size_t i = 0; i < checked.size(); ++i)
      if (checked[i]) done.emplace_back(i >= finalists, std::move(*checked[i]));
    std::stable_sort(done.begin(), done.end(), [](const auto& a, const auto& b) {
      const Score sa = score_of(a.second.energy), sb = score_of(b.second.energy);
      if (sa.tier != sb.tier) return sa.tier < sb.tier;
      if (a.first != b.first) return b.first;
      return sa < sb;
    });
    std::vector<Solution> out;
    for (auto& d : done)
      if (static_cast<int>(out.size()) < options_.alternatives) out.push_back(std::move(d.second));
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
