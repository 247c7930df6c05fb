// The fast matrix pencil kernel compiled for AVX2 (the build adds the
// flags for this file only; the dispatcher calls it only on CPUs that
// support them). Without the flags (another architecture) it forwards to the
// generic kernel and is never selected.
#include "fast_matrix_pencil_kernel.h"

#if defined(__AVX2__)
#define TOF_FAST_MP_NAMESPACE avx2
#define TOF_FAST_MP_ENTRY FastMpKernelAvx2
#define TOF_FAST_MP_VECTOR_LANES 4  // doubles per register
#include "fast_matrix_pencil_kernel.inc"
#else
namespace tof::internal {
void FastMpKernelAvx2(const FastMpShape& shape, FastMpBatch* batch) {
  FastMpKernelGeneric(shape, batch);
}
}  // namespace tof::internal
#endif
