// The fast matrix pencil kernel for the baseline instruction set of the
// target (SSE2 on x86-64): always available.
#define TOF_FAST_MP_NAMESPACE generic
#define TOF_FAST_MP_ENTRY FastMpKernelGeneric
#define TOF_FAST_MP_VECTOR_LANES 2  // doubles per register
#include "fast_matrix_pencil_kernel.inc"
