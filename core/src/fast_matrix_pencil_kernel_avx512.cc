// The fast matrix pencil kernel compiled for AVX512 (the build adds the
// flags for this file only; the dispatcher calls it only on CPUs that
// support them). Without the flags (another architecture) it forwards to the
// generic kernel and is never selected.
#include "fast_matrix_pencil_kernel.h"

#if defined(__AVX512F__)
#define TOF_FAST_MP_NAMESPACE avx512
#define TOF_FAST_MP_ENTRY FastMpKernelAvx512
#define TOF_FAST_MP_VECTOR_LANES 8  // doubles per register
#include "fast_matrix_pencil_kernel.inc"
#else
namespace tof::internal {
void FastMpKernelAvx512(const FastMpShape& shape, FastMpBatch* batch) {
  FastMpKernelGeneric(shape, batch);
}
}  // namespace tof::internal
#endif
