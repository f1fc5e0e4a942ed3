// GPU against CPU on random designs of the search: what
// tests/native/test_gpu_evaluation.cpp asserts and popup-gpu-bench reports.
// Plain C++ over gpu_evaluation.h, so it builds without CUDA too.
//
// The tolerance. Both paths make the same decisions in the same double
// arithmetic (the rasters, the collision tests, the shape-context costs), so
// those terms agree exactly unless a pixel centre or a triangle pair lies
// within rounding of an edge. The optimal assignment of the shape context is
// found by another exact method on each (Jonker-Volgenant on the CPU, the
// Hungarian method on the GPU): the optimum is the same, its sum may differ
// in the last bits. A design agrees when validity, completeness and the
// collision verdict match and |E_gpu - E_cpu| <= kEnergyTolerance *
// max(1, |E_cpu|); at most kDisagreementFraction of the designs may
// disagree (a design within rounding of the bound may stop on one side
// only).
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <vector>

#include "popup/gpu_evaluation.h"
#include "popup/solver.h"
#include "search/worker_pool.h"

namespace popup::gpu_check {

constexpr double kEnergyTolerance = 1e-6;
constexpr double kDisagreementFraction = 0.01;

struct Agreement {
  int designs = 0;
  int valid = 0;        // on the CPU
  int complete = 0;     // on the CPU: not cut short by the bound
  int colliding = 0;    // on the CPU, of the complete ones
  int disagreements = 0;
  double max_difference = 0.0;  // |E_gpu - E_cpu| where the verdicts agree
  // The same, term by term, over the complete designs: which term a disagreement is in.
  double max_term_difference[3] = {0.0, 0.0, 0.0};  // Ec, Ea, Ef
  double median_energy = 0.0;   // of the complete designs on the CPU, collision penalty left out
  bool within_tolerance() const { return disagreements <= kDisagreementFraction * designs; }
};

// Both roots, a few ways of growing each by one node and one of those by
// another: the kinds of tree a search meets.
inline std::vector<Configuration> sample_configurations() {
  std::vector<Configuration> out;
  for (NodeType type : {NodeType::PM, NodeType::VM}) {
    Configuration root;
    root.nodes.push_back(NodeSpec{type, -1, LinkageKind::Root, 0, 0, 0, false, 0});
    out.push_back(root);
    const std::vector<Configuration> grown = expansions(root, 5, 12, 6);
    for (size_t i = 0; i < grown.size(); i += std::max<size_t>(1, grown.size() / 4)) out.push_back(grown[i]);
  }
  const std::vector<Configuration> deeper = expansions(out[1], 5, 12, 6);
  for (size_t i = 0; i < deeper.size(); i += std::max<size_t>(1, deeper.size() / 3)) out.push_back(deeper[i]);
  return out;
}

// Builds every design (a null entry where its genes are invalid) on `threads` threads.
inline std::vector<std::optional<Mechanism>> build_designs(const std::vector<Configuration>& configurations,
                                                           const std::vector<std::vector<double>>& genes,
                                                           const SearchSpace& space, unsigned threads) {
  std::vector<std::optional<Mechanism>> built(genes.size());
  BuildOptions build;
  build.constraint_samples = 61;  // as the search builds them
  WorkerPool(threads).run(genes.size(), [&](size_t i) {
    try {
      built[i] = build_mechanism(decode(configurations[i], genes[i], space), build);
    } catch (const std::exception&) {
    }
  });
  return built;
}

struct Designs {
  std::vector<Configuration> configurations;
  std::vector<std::vector<double>> genes;
  std::vector<std::optional<Mechanism>> built;  // null where the genes are invalid
};

// `per_configuration` designs of each sample configuration, as a search's
// population holds them: valid random designs (most random genes are
// invalid, most others leave the frame) and neighbours of those (some
// invalid, some colliding).
inline Designs sample_designs(const EnergyModel& model, const SearchSpace& space, int per_configuration,
                              std::uint64_t seed, unsigned threads) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> step(0.0, 0.03);
  Designs out;
  auto add = [&](const Configuration& c, std::vector<std::vector<double>> genes, size_t keep, bool valid_only) {
    const std::vector<Configuration> configurations(genes.size(), c);
    std::vector<std::optional<Mechanism>> built = build_designs(configurations, genes, space, threads);
    std::vector<std::vector<double>> kept;
    for (size_t i = 0; i < genes.size() && kept.size() < keep; ++i) {
      if (valid_only) {
        FlatLayout layouts[2];
        double cell_area = 0.0;
        EnergyTerms terms;
        if (!built[i] || !model.flat_layouts(*built[i], layouts, cell_area, terms)) continue;
      }
      kept.push_back(genes[i]);
      out.configurations.push_back(c);
      out.genes.push_back(std::move(genes[i]));
      out.built.push_back(std::move(built[i]));
    }
    return kept;
  };
  for (const Configuration& c : sample_configurations()) {
    const size_t half = static_cast<size_t>(per_configuration) / 2;
    std::vector<std::vector<double>> draws(100 * half, std::vector<double>(static_cast<size_t>(c.gene_count())));
    for (auto& g : draws)
      for (double& x : g) x = uniform(rng);
    std::vector<std::vector<double>> valid = add(c, draws, half, true);
    if (valid.empty()) valid.push_back(draws.front());
    std::vector<std::vector<double>> neighbours;
    for (size_t k = valid.size(); k < static_cast<size_t>(per_configuration); ++k) {
      std::vector<double> g = valid[k % valid.size()];
      for (double& x : g) x = std::clamp(x + step(rng), 0.0, 1.0);
      neighbours.push_back(std::move(g));
    }
    add(c, neighbours, neighbours.size(), false);
  }
  return out;
}

// Evaluates the designs on the CPU (model.evaluate on `threads` threads) and on the GPU.
inline Agreement compare(const EnergyModel& model, const GpuEvaluator& gpu,
                         const std::vector<std::optional<Mechanism>>& designs, double give_up_at, unsigned threads) {
  std::vector<EnergyTerms> cpu(designs.size());
  WorkerPool(threads).run(designs.size(), [&](size_t i) {
    if (!designs[i]) {
      cpu[i].valid = false;
      cpu[i].E = kInvalidEnergy;
      return;
    }
    try {
      cpu[i] = model.evaluate(*designs[i], give_up_at);
    } catch (const std::exception&) {
      cpu[i] = EnergyTerms{};
      cpu[i].valid = false;
      cpu[i].E = kInvalidEnergy;
    }
  });
  std::vector<const Mechanism*> batch;
  for (const std::optional<Mechanism>& m : designs) batch.push_back(m ? &*m : nullptr);
  const std::vector<EnergyTerms> gpu_terms = gpu.evaluate(batch, give_up_at, threads);

  Agreement a;
  std::vector<double> energies;
  for (size_t i = 0; i < designs.size(); ++i) {
    const EnergyTerms &c = cpu[i], &g = gpu_terms[i];
    ++a.designs;
    a.valid += c.valid;
    a.complete += c.valid && c.complete;
    a.colliding += c.valid && c.complete && !c.collision_free;
    if (c.valid && c.complete) energies.push_back(c.collision_free ? c.E : c.E - kCollisionPenalty);
    const bool same_verdict = c.valid == g.valid && (!c.valid || (c.complete == g.complete &&
                                                                  (!c.complete || c.collision_free == g.collision_free)));
    const double difference = std::abs(c.E - g.E);
    if (same_verdict) a.max_difference = std::max(a.max_difference, difference);
    if (same_verdict && c.valid && c.complete) {
      const double terms[3] = {std::abs(c.Ec - g.Ec), std::abs(c.Ea - g.Ea), std::abs(c.Ef - g.Ef)};
      for (int t = 0; t < 3; ++t) a.max_term_difference[t] = std::max(a.max_term_difference[t], terms[t]);
    }
    if (!same_verdict || difference > kEnergyTolerance * std::max(1.0, std::abs(c.E))) ++a.disagreements;
  }
  if (!energies.empty()) {
    std::nth_element(energies.begin(), energies.begin() + energies.size() / 2, energies.end());
    a.median_energy = energies[energies.size() / 2];
  }
  return a;
}

}  // namespace popup::gpu_check
