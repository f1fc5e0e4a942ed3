// The GPU evaluation against the CPU reference on the benchmark cases
// (scripts/bench.py), within the tolerance gpu_comparison.h states. Skipped,
// saying why, where there is no GPU (a build without CUDA, or no device).
#include <gtest/gtest.h>

#include "gpu_comparison.h"
#include "popup/pattern.h"
#include "popup/solver.h"
#include "support.h"

namespace popup {
namespace {

#define SKIP_WITHOUT_GPU()                                                      \
  do {                                                                          \
    const std::string why = gpu_unavailable_reason();                           \
    if (!why.empty()) GTEST_SKIP() << "no GPU to compare with the CPU: " << why; \
  } while (0)

struct Case {
  const char* source;
  const char* target;
};
void PrintTo(const Case& c, std::ostream* out) { *out << c.source << " to " << c.target; }

class GpuAgainstCpu : public ::testing::TestWithParam<Case> {};

TEST_P(GpuAgainstCpu, EnergiesAgreeOnRandomDesigns) {
  SKIP_WITHOUT_GPU();
  const std::string pictures = std::string(POPUP_SOURCE_DIR) + "/blend_samples/pictures/";
  Pattern source = load_pattern(pictures + GetParam().source + ".png");
  Pattern target = load_pattern(pictures + GetParam().target + ".png");
  place_on_page(source, target, PageOptions{});
  // The GPU evaluates the published energy only (the paper preset's).
  SolveOptions options;
  options.preset = Preset::Paper;
  const EnergyModel model(source, target, search_energy_options(options));
  const GpuEvaluator gpu(model);
  const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  const auto designs = gpu_check::sample_designs(model, search_space(source, target, options), 24, 11, threads).built;
  const gpu_check::Agreement full = gpu_check::compare(model, gpu, designs, 1e300, threads);
  // The designs must exercise every stage, or agreement means little.
  EXPECT_GT(full.valid, full.designs / 10);
  EXPECT_GT(full.colliding, 0);
  EXPECT_LT(full.colliding, full.complete);
  EXPECT_TRUE(full.within_tolerance()) << full.disagreements << " of " << full.designs << " designs disagree";
  EXPECT_LT(full.max_difference, 1e-6);
  // With a bound half the designs cannot beat: the early stops agree too.
  const gpu_check::Agreement bounded = gpu_check::compare(model, gpu, designs, full.median_energy, threads);
  EXPECT_LT(bounded.complete, full.complete);
  EXPECT_TRUE(bounded.within_tolerance()) << bounded.disagreements << " of " << bounded.designs << " designs disagree";
  EXPECT_LT(bounded.max_difference, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(BenchmarkCases, GpuAgainstCpu,
                         ::testing::Values(Case{"disk", "triangle"}, Case{"square", "disk"}, Case{"square", "triangle"},
                                           Case{"car", "robot"}, Case{"egg", "chick"},
                                           Case{"caterpillar", "butterfly"}),
                         [](const ::testing::TestParamInfo<Case>& p) {
                           return std::string(p.param.source) + "_" + p.param.target;
                         });

TEST(GpuEvaluation, SolverSaysWhyWhenTheGpuIsMissing) {
  const std::string why = gpu_unavailable_reason();
  if (why.empty()) GTEST_SKIP() << "a GPU is present: nothing is missing";
  SolveOptions options;
  options.device = Device::Cuda;
  const std::string pictures = std::string(POPUP_SOURCE_DIR) + "/blend_samples/pictures/";
  Pattern source = load_pattern(pictures + "disk.png"), target = load_pattern(pictures + "triangle.png");
  place_on_page(source, target, PageOptions{});
  const std::string message = testing::error_message([&] { solve(source, target, options); });
  EXPECT_NE(message.find(why), std::string::npos) << message;
}

TEST(GpuEvaluation, AutoTakesTheGpuForThePaperPresetOnlyWhereOneCanBeUsed) {
  const std::string pictures = std::string(POPUP_SOURCE_DIR) + "/blend_samples/pictures/";
  Pattern source = load_pattern(pictures + "disk.png"), target = load_pattern(pictures + "triangle.png");
  place_on_page(source, target, PageOptions{});
  const Device gpu_if_any = gpu_unavailable_reason().empty() ? Device::Cuda : Device::Cpu;
  SolveOptions paper;
  paper.preset = Preset::Paper;
  paper.max_mechanisms = 1;
  paper.max_extended = 0;
  paper.ga.runs = 1;
  paper.ga.generations = 2;
  paper.ga.population = 16;
  EXPECT_EQ(solve(source, target, paper).stats.device, gpu_if_any);
  SolveOptions fast;
  fast.max_mechanisms = 1;
  fast.max_extended = 0;
  fast.fast.root_generations = 2;
  fast.fast.evaluation_budget = 100;
  EXPECT_EQ(solve(source, target, fast).stats.device, Device::Cpu);
}

TEST(GpuEvaluation, DeviceNames) {
  EXPECT_EQ(device_from_string("auto"), Device::Auto);
  EXPECT_EQ(device_from_string("cpu"), Device::Cpu);
  EXPECT_EQ(device_from_string("cuda"), Device::Cuda);
  EXPECT_STREQ(to_string(Device::Cuda), "cuda");
  EXPECT_NE(testing::error_message([] { device_from_string("gpu"); }).find("auto, cpu or cuda"), std::string::npos);
}

}  // namespace
}  // namespace popup
