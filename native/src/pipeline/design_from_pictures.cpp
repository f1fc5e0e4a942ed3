#include "popup/design_from_pictures.h"

#include <algorithm>
#include <chrono>
#include <exception>
#include <optional>
#include <sstream>

#include "popup/error.h"
#include "search/worker_pool.h"

namespace popup {

namespace {

// One of the search's designs, finished: simulated, refined, and what a
// reader sees of it.
struct Finished {
  Design design;
  const Solution* solution = nullptr;
  double rank = 0.0;  // lower is better
};

Finished finish(const Solution& solution, const Design& common, const Pattern& source, const Pattern& given_target,
                const DesignOptions& options) {
  Finished f{common, &solution};
  Design& design = f.design;
  // The target picture where the search placed it for this design.
  Pattern target = given_target;
  target.placement.origin_mm += solution.target_shift_mm;
  design.target->bounds = target.bounds_mm();
  design.tree = solution.tree;
  simulate(design);
  // The energy stays the search's, so that the design and its alternatives
  // rank on one scale; the refined patches' own energy goes in the
  // refinement report. (It is no fair score of the cut: the published
  // energy normalises the areas by the paper's, which cutting shrinks.)
  design.energy = solution.energy;
  if (options.refine) {
    const RefinementReport report = refine(design, source, target, options.refinement);
    if (!report.cropped_patches.empty()) {
      // The refined design passed the full checks, collisions included, or
      // its cuts were undone: only the areas and shapes changed.
      EnergyOptions refined = final_energy_options(options.solve);
      refined.check_collisions = false;
      design.refinement->energy = EnergyModel(source, target, refined).evaluate(design.mechanism);
    }
  }
  design.fidelity = fidelity(design.mechanism, source, target);
  // The fast preset ranks by what is seen once refined (the Seen objective
  // with the exact IoU of the refined design); the paper's by its energy.
  const EnergyTerms& e = solution.energy;
  const bool free = e.collision_free && e.valid;
  if (options.solve.preset == Preset::Fast) {
    // A reader judges a pop-up by its weaker picture as well: the worse
    // state's IoU counts twice, within the weight both have in
    // seen_objective, so that the flip term weighs as much as there.
    const EnergyOptions energy = final_energy_options(options.solve);
    const double* iou = design.fidelity->iou;
    const double shortfall = (2.0 / 3.0) * ((1.0 - iou[0]) + (1.0 - iou[1]) + (1.0 - std::min(iou[0], iou[1])));
    f.rank = energy.shape_weight * energy.seen_weight * shortfall + (1.0 - energy.shape_weight) * e.seen_flip;
  } else {
    f.rank = e.E;
  }
  if (!free) f.rank += kCollisionPenalty;
  return f;
}

}  // namespace

Design design_from_pictures(const std::string& source_path, const std::string& target_path,
                            const DesignOptions& options, const ProgressCallback& progress) {
  options.solve.validate();
  check_page_size(options.page.width_mm, options.page.height_mm);  // before the pictures are read
  if (options.solve.target_shift_mm > options.page.margin_mm) {
    std::ostringstream message;
    message << "the target picture may move at most the page's margin (" << options.page.margin_mm << " mm), not "
            << options.solve.target_shift_mm << " mm";
    throw Error(message.str());
  }
  // Reading the pictures counts against the time limit and may be cancelled.
  const auto start = std::chrono::steady_clock::now();
  SolveOptions search = options.solve;
  const auto before_search = [&] {
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (progress && !progress(Progress{0.0, kInvalidEnergy, 0, seconds}))
      throw Error("cancelled while reading the pictures, before the search had a design");
    if (options.solve.time_limit_s > 0 && seconds >= options.solve.time_limit_s)
      throw Error("the time limit of " + std::to_string(options.solve.time_limit_s) + " s ran out while reading the "
                  "pictures: allow more time or use smaller pictures");
    if (options.solve.time_limit_s > 0) search.time_limit_s = options.solve.time_limit_s - seconds;
  };
  Pattern source = load_pattern(source_path);
  before_search();
  Pattern target = load_pattern(target_path);
  place_on_page(source, target, options.page);
  before_search();
  const SolveResult result = solve(source, target, search, progress);
  if (result.solutions.empty())
    throw Error("no valid design found for these pictures; try more mechanisms or extended patches");

  const SolveOptions& o = options.solve;
  Design common;
  common.page_width_mm = options.page.width_mm;
  common.page_height_mm = options.page.height_mm;
  common.source = PatternReference{source_path, source.bounds_mm()};
  common.target = PatternReference{target_path, target.bounds_mm()};
  common.options.ground_collision = o.ground_collision;
  common.options.search = SearchRequest{to_string(o.preset), o.seed,          o.max_mechanisms, o.max_extended,
                                        o.alternatives,      o.time_limit_s, options.refine,
                                        o.target_shift_mm};

  // Each design is refined on its own (CGAL objects are never shared), so
  // they are finished side by side.
  std::vector<std::optional<Finished>> done(result.solutions.size());
  std::vector<std::exception_ptr> failed(done.size());
  WorkerPool(std::max(1u, std::min(o.thread_count(), static_cast<unsigned>(done.size())))).run(done.size(), [&](size_t i) {
    try {
      done[i] = finish(result.solutions[i], common, source, target, options);
    } catch (...) {
      failed[i] = std::current_exception();
    }
  });
  std::vector<Finished> finished;
  for (size_t i = 0; i < done.size(); ++i) {
    if (failed[i]) std::rethrow_exception(failed[i]);
    finished.push_back(std::move(*done[i]));
  }
  std::stable_sort(finished.begin(), finished.end(), [](const Finished& a, const Finished& b) { return a.rank < b.rank; });

  Design design = std::move(finished.front().design);
  for (size_t i = 1; i < finished.size(); ++i) {
    const Design& alternative = finished[i].design;
    std::optional<Eigen::Vector4d> moved;
    if (alternative.target->bounds != design.target->bounds) moved = alternative.target->bounds;
    design.alternatives.push_back(Alternative{*alternative.energy, finished[i].solution->configuration.describe(),
                                              alternative.tree, alternative.outlines, alternative.fidelity, moved});
  }
  const SolveStats& stats = result.stats;
  SolveSummary& summary = design.solve.emplace();
  summary.preset = to_string(o.preset);
  summary.configuration = finished.front().solution->configuration.describe();
  summary.evaluations = stats.evaluations;
  summary.repeats = stats.repeats;
  summary.seconds = stats.seconds;
  summary.evaluations_per_second = stats.seconds > 0 ? static_cast<double>(stats.evaluations) / stats.seconds : 0.0;
  summary.configurations = stats.configurations;
  summary.device = to_string(stats.device);
  summary.cancelled = stats.cancelled;
  summary.timed_out = stats.timed_out;
  return design;
}

}  // namespace popup
