#include "popup/design_from_pictures.h"

#include <chrono>

#include "popup/error.h"

namespace popup {

Design design_from_pictures(const std::string& source_path, const std::string& target_path,
                            const DesignOptions& options, const ProgressCallback& progress) {
  options.solve.validate();
  check_page_size(options.page.width_mm, options.page.height_mm);  // before the pictures are read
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

  const Solution& best = result.solutions.front();
  const SolveOptions& o = options.solve;
  Design design;
  design.page_width_mm = options.page.width_mm;
  design.page_height_mm = options.page.height_mm;
  design.source = PatternReference{source_path, source.bounds_mm()};
  design.target = PatternReference{target_path, target.bounds_mm()};
  design.options = {{"preset", to_string(o.preset)},   {"seed", o.seed},
                    {"max_mechanisms", o.max_mechanisms}, {"max_extended", o.max_extended},
                    {"ground_collision", o.ground_collision}, {"time_limit", o.time_limit_s},
                    {"alternatives", o.alternatives}, {"refine", options.refine}};
  design.tree = best.tree;
  simulate(design);
  // The energy stays the search's, so that the design and its alternatives
  // rank on one scale; the refined patches' own energy goes in the
  // refinement report. (It is no fair score of the cut: the published
  // energy normalises the areas by the paper's, which cutting shrinks.)
  design.energy = best.energy;
  if (options.refine) {
    const RefinementReport report = refine(design, source, target, options.refinement);
    if (!report.cropped_patches.empty())
      design.refinement["energy"] =
          energy_to_json(EnergyModel(source, target, final_energy_options(o)).evaluate(design.mechanism));
  }
  for (size_t i = 1; i < result.solutions.size(); ++i)
    design.alternatives.push_back({{"energy", energy_to_json(result.solutions[i].energy)},
                                   {"configuration", result.solutions[i].configuration.describe()},
                                   {"linkage_tree", tree_to_json(result.solutions[i].tree)}});
  const SolveStats& stats = result.stats;
  design.solve = {{"preset", to_string(o.preset)},
                  {"configuration", best.configuration.describe()},
                  {"evaluations", stats.evaluations},
                  {"repeats", stats.repeats},
                  {"seconds", stats.seconds},
                  {"evaluations_per_second", stats.seconds > 0 ? static_cast<double>(stats.evaluations) / stats.seconds : 0.0},
                  {"configurations", stats.configurations},
                  {"device", to_string(stats.device)},
                  {"cancelled", stats.cancelled},
                  {"timed_out", stats.timed_out}};
  return design;
}

}  // namespace popup
