#include "tof/wire/resident_message_buffers.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace tof::wire {

void KeepMessageBuffersResident() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 128 << 20);
#endif
}

}  // namespace tof::wire
