#pragma once
// Process-wide allocator policy for programs that send or receive frames.

namespace tof::wire {

// Every frame allocates its message buffers (the serialized request, 128 KiB
// for a 128 x 128 uint16 four-tap frame and 8 MiB at 1024 x 1024, and the
// response maps) and frees them once answered. glibc's defaults return such
// blocks to the kernel on free (mmap for large blocks, trimming of the heap
// top), so the next frame faults every page in again inside memcpy. This
// keeps up to 128 MiB of freed heap and serves blocks below 32 MiB (glibc's
// upper limit for the mmap threshold) from it, so frame after frame reuses
// the same resident pages. Call once, first thing in main(); a no-op where
// the C library has no mallopt.
void KeepMessageBuffersResident();

}  // namespace tof::wire
