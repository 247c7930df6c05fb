// The batch kernels' dispatcher: the widest variant the CPU runs, capped by
// TOF_FAST_MP_ISA. Until the variants computed in slices of their register
// width AVX2 was never chosen, and a CPU without AVX-512 ran the generic
// variant. The expectations follow the CPU's own feature bits, so on an
// AVX-512 CPU the default case checks the top of the order and the "avx2"
// request the step below it.

#include "../../core/src/kernel_isa.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

namespace tof::internal {
namespace {

// What this CPU can run, independently of the dispatcher.
bool CpuRunsAvx512() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f") &&
         __builtin_cpu_supports("avx512dq") &&
         __builtin_cpu_supports("avx512vl");
#else
  return false;
#endif
}
bool CpuRunsAvx2() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  return false;
#endif
}

// The variant chosen with TOF_FAST_MP_ISA set to `request` (null: unset).
std::string Chosen(const char* request) {
  if (request == nullptr) {
    unsetenv("TOF_FAST_MP_ISA");
  } else {
    setenv("TOF_FAST_MP_ISA", request, 1);
  }
  const std::string name = KernelIsaName(SelectKernelIsa());
  unsetenv("TOF_FAST_MP_ISA");
  return name;
}

TEST(KernelIsa, DefaultIsTheWidestTheCpuRuns) {
  const std::string widest = CpuRunsAvx512() ? "avx512"
                             : CpuRunsAvx2() ? "avx2"
                                             : "generic";
  EXPECT_EQ(Chosen(nullptr), widest);
  EXPECT_EQ(Chosen("avx512"), widest);
}

TEST(KernelIsa, ARequestCapsTheChoice) {
  EXPECT_EQ(Chosen("avx2"), CpuRunsAvx2() ? "avx2" : "generic");
  EXPECT_EQ(Chosen("generic"), "generic");
}

TEST(KernelIsa, AnUnknownRequestRunsGeneric) {
  EXPECT_EQ(Chosen("sse9"), "generic");
  EXPECT_EQ(Chosen(""), "generic");
}

}  // namespace
}  // namespace tof::internal
