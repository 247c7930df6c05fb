// The fast matrix pencil kernel for the baseline instruction set of the
// target (SSE2 on x86-64): always available.
#define TOF_FAST_MP_NAMESPACE generic
#define TOF_FAST_MP_ENTRY FastMpKernelGeneric
#include "fast_matrix_pencil_kernel.inc"
