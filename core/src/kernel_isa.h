#pragma once
// Internal: which instruction-set variant of the batch kernels (fast matrix
// pencil, batched polishing) runs. Each kernel is compiled once per variant
// (generic x86-64, AVX2 + FMA, AVX-512) and picked at run time, so a default
// (portable) build still uses the CPU's wide vectors.

namespace tof::internal {

enum class KernelIsa { kGeneric, kAvx2, kAvx512 };

// AVX-512 when the CPU has it, else generic. The environment variable
// TOF_FAST_MP_ISA=generic|avx2|avx512 requests one (for measurements and
// tests); a request the CPU cannot run gives generic. AVX2 is never picked
// automatically: with GCC 12 its 8-lane masks lower to scalar code and it
// measured slower than generic (docs/performance.md). Read at every call.
KernelIsa SelectKernelIsa();

// "generic", "avx2" or "avx512".
const char* KernelIsaName(KernelIsa isa);

}  // namespace tof::internal
