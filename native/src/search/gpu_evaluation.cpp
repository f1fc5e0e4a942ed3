#include "popup/gpu_evaluation.h"

#include "popup/error.h"

namespace popup {

const char* to_string(Device device) {
  switch (device) {
    case Device::Cpu: return "cpu";
    case Device::Cuda: return "cuda";
    default: return "auto";
  }
}

Device device_from_string(const std::string& name) {
  if (name == "auto") return Device::Auto;
  if (name == "cpu") return Device::Cpu;
  if (name == "cuda") return Device::Cuda;
  throw Error("unknown device '" + name + "' (expected auto, cpu or cuda)");
}

#ifndef POPUP_WITH_CUDA
// The CUDA build (native/cuda/) defines these instead.

std::string gpu_unavailable_reason() {
  return "built without CUDA: configure with -DPOPUP_CUDA=ON on a machine with the CUDA toolkit (nvcc)";
}

struct GpuEvaluator::Impl {};

GpuEvaluator::GpuEvaluator(const EnergyModel&) { throw Error("no GPU evaluation: " + gpu_unavailable_reason()); }
GpuEvaluator::~GpuEvaluator() = default;

std::vector<EnergyTerms> GpuEvaluator::evaluate(const std::vector<const Mechanism*>&, const std::vector<double>&,
                                                unsigned) const {
  throw Error("no GPU evaluation: " + gpu_unavailable_reason());
}

std::string GpuEvaluator::device_name() const { return {}; }
#endif

}  // namespace popup
