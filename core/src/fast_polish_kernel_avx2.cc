// The polishing kernel compiled for AVX2 (the build adds the flags for
// this file only; the dispatcher calls it only on CPUs that support them).
// Without the flags (another architecture) it forwards to the generic kernel
// and is never selected.
#include "fast_polish_kernel.h"

#if defined(__AVX2__)
#define TOF_FAST_POLISH_NAMESPACE avx2
#define TOF_FAST_POLISH_ENTRY FastPolishKernelAvx2
#define TOF_FAST_POLISH_VECTOR_LANES 4  // doubles per register
#include "fast_polish_kernel.inc"
#else
namespace tof::internal {
void FastPolishKernelAvx2(const FastPolishShape& shape,
                          FastPolishBatch* batch) {
  FastPolishKernelGeneric(shape, batch);
}
}  // namespace tof::internal
#endif
