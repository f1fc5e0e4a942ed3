// popup-gpu-bench: the GPU evaluation against the CPU on one machine, in one
// run: agreement (gpu_comparison.h), evaluations per second on every core
// and on the GPU, and the wall time of the fast and paper presets on each.
// It reads the pictures decoded already (cv::FileStorage, one BGRA matrix
// per picture name), so that it needs OpenCV's core and imgproc only.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <opencv2/core.hpp>
#include <sstream>
#include <string>
#include <thread>

#include "gpu_comparison.h"
#include "popup/error.h"
#include "popup/pattern.h"
#include "popup/solver.h"
#include "search/worker_pool.h"

namespace {

using namespace popup;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

struct Case {
  std::string name, source, target;
};

const std::vector<Case> kCases{{"disk-triangle", "disk", "triangle"},     {"square-disk", "square", "disk"},
                               {"square-triangle", "square", "triangle"}, {"car-robot", "car", "robot"},
                               {"egg-chick", "egg", "chick"},             {"caterpillar-butterfly", "caterpillar", "butterfly"}};

std::ostringstream report;
void say(const std::string& line) {
  std::cout << line << std::endl;
  report << line << "\n";
}

std::string format(const char* pattern, double a = 0, double b = 0, double c = 0, double d = 0, double e = 0,
                   double f = 0) {
  char text[512];
  std::snprintf(text, sizeof text, pattern, a, b, c, d, e, f);
  return text;
}

// Designs evaluated per second: built and evaluated as the search does, on
// every core or with the GPU.
double rate(const EnergyModel& model, const GpuEvaluator* gpu, const std::vector<Configuration>& configurations,
            const std::vector<std::vector<double>>& genes, const SearchSpace& space, unsigned threads) {
  const Clock::time_point start = Clock::now();
  const auto designs = gpu_check::build_designs(configurations, genes, space, threads);
  if (gpu) {
    std::vector<const Mechanism*> batch;
    for (const auto& m : designs) batch.push_back(m ? &*m : nullptr);
    gpu->evaluate(batch, 1e300, threads);
  } else {
    WorkerPool(threads).run(designs.size(), [&](size_t i) {
      try {
        if (designs[i]) model.evaluate(*designs[i]);
      } catch (const std::exception&) {
      }
    });
  }
  return static_cast<double>(genes.size()) / seconds_since(start);
}

int run(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: popup-gpu-bench PICTURES.yml OUT_DIR [--paper-limit S] [--rate-designs N] [--cases a,b]\n";
    return 2;
  }
  double paper_limit = 30.0;
  int rate_designs = 100;
  std::string only;
  for (int i = 3; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--paper-limit") paper_limit = std::stod(argv[i + 1]);
    else if (flag == "--rate-designs") rate_designs = std::stoi(argv[i + 1]);
    else if (flag == "--cases") only = argv[i + 1];
    else throw Error("unknown option " + flag);
  }
  cv::FileStorage pictures(argv[1], cv::FileStorage::READ);
  if (!pictures.isOpened()) throw Error(std::string("cannot read decoded pictures from ") + argv[1]);
  auto picture = [&](const std::string& name) {
    cv::Mat image;
    pictures[name] >> image;
    if (image.empty()) throw Error("no picture '" + name + "' in " + argv[1]);
    return analyse_picture(image, name + ".png");
  };
  const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  if (!gpu_unavailable_reason().empty()) throw Error("no GPU: " + gpu_unavailable_reason());

  for (const Case& c : kCases) {
    if (!only.empty() && ("," + only + ",").find("," + c.name + ",") == std::string::npos) continue;
    Pattern source = picture(c.source), target = picture(c.target);
    place_on_page(source, target, PageOptions{});
    // The GPU evaluates the published energy only (the paper preset's).
    SolveOptions defaults;
    defaults.preset = Preset::Paper;
    const EnergyModel model(source, target, search_energy_options(defaults));
    const GpuEvaluator gpu(model);
    if (report.tellp() == 0) say("device: " + gpu.device_name() + ", " + std::to_string(threads) + " CPU threads");
    const SearchSpace space = search_space(source, target, defaults);

    // Agreement.
    const gpu_check::Designs designs = gpu_check::sample_designs(model, space, 60, 11, threads);
    const gpu_check::Agreement full = gpu_check::compare(model, gpu, designs.built, 1e300, threads);
    const gpu_check::Agreement cut = gpu_check::compare(model, gpu, designs.built, full.median_energy, threads);
    for (const auto* a : {&full, &cut})
      say(c.name + (a == &cut ? " agreement, bounded" : " agreement") +
          format(": %.0f designs, %.0f valid, %.0f complete, %.0f colliding; %.0f disagree, max |dE| %.3g", a->designs,
                 a->valid, a->complete, a->colliding, a->disagreements, a->max_difference) +
          format(" (Ec %.3g, Ea %.3g, Ef %.3g)", a->max_term_difference[0], a->max_term_difference[1],
                 a->max_term_difference[2]));

    // Evaluations per second.
    const gpu_check::Designs population = gpu_check::sample_designs(model, space, rate_designs, 23, threads);
    rate(model, &gpu, population.configurations, population.genes, space, threads);  // warm up
    const double cpu_rate = rate(model, nullptr, population.configurations, population.genes, space, threads);
    const double gpu_rate = rate(model, &gpu, population.configurations, population.genes, space, threads);
    size_t valid = 0;
    for (const auto& m : population.built) valid += m.has_value();
    say(c.name + format(" evaluations/s: CPU %.0f, GPU %.0f, x%.1f (%.0f designs, %.0f valid)", cpu_rate, gpu_rate,
                        gpu_rate / cpu_rate, static_cast<double>(population.genes.size()), static_cast<double>(valid)));

    // The presets: the fast one on the CPU only (it ranks by what is seen, which the GPU does not evaluate).
    for (Preset preset : {Preset::Fast, Preset::Paper})
      for (Device device : {Device::Cpu, Device::Cuda}) {
        if (preset == Preset::Fast && device == Device::Cuda) continue;
        SolveOptions options;
        options.preset = preset;
        options.device = device;
        if (preset == Preset::Paper) options.time_limit_s = paper_limit;
        const Clock::time_point start = Clock::now();
        const SolveResult result = solve(source, target, options);
        const double wall = seconds_since(start);
        const EnergyTerms e = result.solutions.empty() ? EnergyTerms{} : result.solutions.front().energy;
        say(c.name + " " + to_string(preset) + " " + to_string(result.stats.device) +
            format(": %.2f s, %.0f evaluations, %.0f /s, E %.4f, ", wall, static_cast<double>(result.stats.evaluations),
                   static_cast<double>(result.stats.evaluations) / result.stats.seconds, e.E) +
            (e.collision_free ? "collision-free" : "COLLIDING") +
            (result.stats.timed_out ? " (time limit)" : "") +
            (result.solutions.empty() ? "" : ", " + result.solutions.front().configuration.describe()));
      }
  }
  std::ofstream(std::string(argv[2]) + "/bench.txt") << report.str();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "popup-gpu-bench: " << e.what() << "\n";
    return 1;
  }
}
