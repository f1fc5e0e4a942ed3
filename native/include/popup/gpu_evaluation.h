// Optional GPU evaluation of the search energy (CMake option POPUP_CUDA).
//
// A whole population at once: the CPU decodes and builds the mechanisms,
// lays out the flat states, traces the covered outlines and describes them,
// and samples the motion (its kinematics); the GPU rasterises both flat
// states (coverage and the top layer, z-buffered) and counts the area and
// flip terms, matches the outlines' shape contexts to the patterns', and
// tests every pair of patches that may not touch, triangle against
// triangle, at every sample of the motion. The stages and the early stops
// against a bound are those of EnergyModel::evaluate, which stays the
// reference and the fallback; the arithmetic is double precision (float
// where the CPU's is), so the two agree to rounding (native/cuda/
// gpu_comparison.h states the tolerance, tests/native/
// test_gpu_evaluation.cpp checks it).
//
// Without CUDA this header still compiles: gpu_unavailable_reason() says
// "built without CUDA" and GpuEvaluator's constructor throws it.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "popup/energy.h"
#include "popup/mechanism.h"

namespace popup {

enum class Device { Auto, Cpu, Cuda };
const char* to_string(Device device);
Device device_from_string(const std::string& name);  // auto, cpu or cuda; throws popup::Error

// Empty when a CUDA device can evaluate; otherwise why not, for a user.
std::string gpu_unavailable_reason();

class GpuEvaluator {
 public:
  // Throws popup::Error saying why when no GPU can be used.
  explicit GpuEvaluator(const EnergyModel& model);
  ~GpuEvaluator();
  GpuEvaluator(const GpuEvaluator&) = delete;
  GpuEvaluator& operator=(const GpuEvaluator&) = delete;

  // As model.evaluate(*batch[i], give_up_at[i]) for each; a null entry is
  // an invalid design. The CPU stages run on `threads` threads. One batch at
  // a time: not for calls from several threads at once.
  std::vector<EnergyTerms> evaluate(const std::vector<const Mechanism*>& batch, const std::vector<double>& give_up_at,
                                    unsigned threads) const;
  // With one bound for all.
  std::vector<EnergyTerms> evaluate(const std::vector<const Mechanism*>& batch, double give_up_at,
                                    unsigned threads) const {
    return evaluate(batch, std::vector<double>(batch.size(), give_up_at), threads);
  }
  // The device, in words ("NVIDIA H100 80GB HBM3").
  std::string device_name() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace popup
