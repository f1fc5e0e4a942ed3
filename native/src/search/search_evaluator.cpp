#include "search_evaluator.h"

#include <algorithm>
#include <optional>
#include <set>

#include "popup/error.h"

namespace popup {

Score score_of(const EnergyTerms& e) {
  if (!e.valid) return Score{};
  return Score{e.complete && e.collision_free ? 0 : 1, e.objective};
}

Evaluator::Evaluator(std::vector<const EnergyModel*> models, const SearchSpace& space, const EvaluatorOptions& options,
                     const ProgressCallback& progress, Clock::time_point started)
    : models_(std::move(models)), space_(space), options_(options), progress_(progress), start_(started) {
  options_.threads = std::max(1u, options_.threads);
  pool_ = std::make_unique<WorkerPool>(options_.threads);
  const EnergyModel& first = *models_.front();
  if (options_.device == Device::Cuda) {
    gpu_ = std::make_unique<GpuEvaluator>(first);  // says why when there is no GPU
    if (first.options().objective != Objective::Published)
      throw Error("the GPU evaluates the published energy only: use --preset paper with --device cuda, "
                  "or --device cpu (or auto) for the fast preset");
    if (models_.size() > 1) throw Error("the GPU evaluates the target picture in one placement only");
  } else if (options_.device == Device::Auto && options_.gpu_when_auto && models_.size() == 1 &&
             gpu_unavailable_reason().empty()) {
    try {
      gpu_ = std::make_unique<GpuEvaluator>(first);
    } catch (const Error&) {
      // The device went away or is out of memory: the CPU does it all.
    }
  }
}

double Evaluator::elapsed() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

void Evaluator::note(const Configuration& c, const Genes& genes, const Score& s) {
  const std::string key = c.key();
  auto it = archive_.find(key);
  if (it == archive_.end() || s < it->second.score) archive_[key] = Candidate{c, genes, s};
  if (best_.configuration.nodes.empty() || s < best_.score) best_ = Candidate{c, genes, s};
}

void Evaluator::report() {
  const double fraction_by_work =
      std::min(1.0, static_cast<double>(evaluations_ + repeats_) / static_cast<double>(planned_));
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
      throw SearchStopped{};
    }
  }
  if (options_.time_limit_s > 0 && elapsed() > options_.time_limit_s) {
    timed_out_ = true;
    throw SearchStopped{};
  }
}

void Evaluator::report_done() {
  if (!progress_ || cancelled_) return;
  Progress p;
  p.fraction = 1.0;
  p.best_energy = best_.score.energy;
  p.evaluations = evaluations_;
  p.seconds = elapsed();
  if (!progress_(p)) cancelled_ = true;
}

Score Evaluator::evaluate_one(const Trial& trial) const {
  try {
    const Mechanism m = build_mechanism(decode(*trial.configuration, trial.genes, space_), options_.build);
    return score_of(model(trial.configuration->placement).evaluate(m, trial.bound));
  } catch (const std::exception&) {
    // Invalid parameters (popup::Error) or a failure deep inside a
    // library: either way this candidate is out, and the search goes on.
    return Score{};
  }
}

// Mechanisms built on every core, then the batch on the GPU at once.
void Evaluator::evaluate_on_gpu(const std::vector<Trial>& trials, size_t begin, size_t end,
                                std::vector<Score>& scores) {
  std::vector<std::optional<Mechanism>> built(end - begin);
  pool_->run(end - begin, [&](size_t k) {
    const Trial& t = trials[begin + k];
    try {
      built[k] = build_mechanism(decode(*t.configuration, t.genes, space_), options_.build);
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
  const std::vector<EnergyTerms> terms = gpu_->evaluate(mechanisms, bounds, options_.threads);
  for (size_t i = begin; i < end; ++i) scores[i] = score_of(terms[i - begin]);
}

std::vector<Score> Evaluator::evaluate(const std::vector<Trial>& trials) {
  std::vector<Score> scores(trials.size());
  const size_t chunk =
      gpu_ ? options_.gpu_chunk : std::max(options_.min_cpu_chunk, options_.cpu_chunk_per_thread * options_.threads);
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

std::vector<Score> Evaluator::evaluate(const Configuration& c, const std::vector<Genes>& batch) {
  std::vector<Trial> trials;
  for (const Genes& g : batch) trials.push_back(Trial{&c, g, kNoBound});
  return evaluate(trials);
}

std::vector<Score> Evaluator::evaluate_distinct(const Configuration& c, const std::vector<Genes>& population,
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

}  // namespace popup
