#include "tof/wire/resident_message_buffers.h"

#if __has_include(<malloc.h>)
#include <malloc.h>
#endif

namespace tof::wire {

void KeepMessageBuffersResident() {
#if defined(M_MMAP_THRESHOLD) && defined(M_TRIM_THRESHOLD)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 128 << 20);
#endif
}

}  // namespace tof::wire
