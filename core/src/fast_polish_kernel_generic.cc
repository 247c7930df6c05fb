// The polishing kernel for the baseline instruction set of the target (SSE2
// on x86-64): always available.
#define TOF_FAST_POLISH_NAMESPACE generic
#define TOF_FAST_POLISH_ENTRY FastPolishKernelGeneric
#define TOF_FAST_POLISH_VECTOR_LANES 2  // doubles per register
#include "fast_polish_kernel.inc"
