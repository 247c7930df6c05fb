#include "kernel_isa.h"

#include <cstdlib>
#include <string>

namespace tof::internal {

KernelIsa SelectKernelIsa() {
  const char* requested = std::getenv("TOF_FAST_MP_ISA");
  const std::string want = requested != nullptr ? requested : "avx512";
#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && \
    defined(TOF_KERNEL_X86_VARIANTS)
  __builtin_cpu_init();
  // The AVX-512 variant is compiled with F, DQ and VL.
  if (want == "avx512" && __builtin_cpu_supports("avx512f") &&
      __builtin_cpu_supports("avx512dq") &&
      __builtin_cpu_supports("avx512vl")) {
    return KernelIsa::kAvx512;
  }
  if ((want == "avx512" || want == "avx2") && __builtin_cpu_supports("avx2") &&
      __builtin_cpu_supports("fma")) {
    return KernelIsa::kAvx2;
  }
#endif
  return KernelIsa::kGeneric;
}

const char* KernelIsaName(KernelIsa isa) {
  switch (isa) {
    case KernelIsa::kAvx512:
      return "avx512";
    case KernelIsa::kAvx2:
      return "avx2";
    case KernelIsa::kGeneric:
      break;
  }
  return "generic";
}

}  // namespace tof::internal
