#pragma once
// Internal: which instruction-set variant of the batch kernels (fast matrix
// pencil, batched polishing) runs. Each kernel is compiled once per variant
// (generic x86-64, AVX2 + FMA, AVX-512) and picked at run time, so a default
// (portable) build still uses the CPU's wide vectors.

namespace tof::internal {

enum class KernelIsa { kGeneric, kAvx2, kAvx512 };

// The widest variant the CPU runs: AVX-512, else AVX2 + FMA, else generic.
// The environment variable TOF_FAST_MP_ISA=generic|avx2|avx512 caps it (for
// measurements and tests): a request the CPU cannot run gives the widest
// narrower variant it can, so a request is honoured exactly when
// KernelIsaName() of the result equals it; any other value gives generic.
// Read at every call.
KernelIsa SelectKernelIsa();

// "generic", "avx2" or "avx512".
const char* KernelIsaName(KernelIsa isa);

}  // namespace tof::internal
