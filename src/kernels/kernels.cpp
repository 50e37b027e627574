#include "sph_kernels.h"

namespace flotsam {

std::optional<KernelType> kernelFromName(std::string_view name) {
  if (name == CubicSplineKernel::kName) return KernelType::CubicSpline;
  if (name == WendlandC2Kernel::kName) return KernelType::WendlandC2;
  return std::nullopt;
}

const char* kernelName(KernelType type) {
  return type == KernelType::WendlandC2 ? WendlandC2Kernel::kName : CubicSplineKernel::kName;
}

}  // namespace flotsam
