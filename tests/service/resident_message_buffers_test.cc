// KeepMessageBuffersResident: a frame-sized block comes from the heap, not
// its own mmap, and freeing it keeps its pages (no trim). A test binary of
// its own: it needs glibc's default policy before the call and leaves the
// new one behind.

#include "tof/wire/resident_message_buffers.h"

#include <gtest/gtest.h>
#include <malloc.h>

#include <cstdlib>
#include <cstring>

namespace tof::wire {
namespace {

constexpr std::size_t kFrameBytes = 8 << 20;  // a 1024^2 uint16 four-tap frame

TEST(KeepMessageBuffersResident, FrameBlocksStayOnTheHeapAfterFree) {
  KeepMessageBuffersResident();
  const struct mallinfo2 before = mallinfo2();
  void* block = std::malloc(kFrameBytes);
  ASSERT_NE(block, nullptr);
  std::memset(block, 1, kFrameBytes);  // fault the pages in
  // glibc's default serves a block this large by mmap (128 KiB threshold).
  EXPECT_EQ(mallinfo2().hblks, before.hblks) << "the block was mmapped";
  std::free(block);
  // glibc's default trims a free heap top above 128 KiB back to the kernel.
  const struct mallinfo2 after = mallinfo2();
  EXPECT_GE(after.arena, kFrameBytes) << "the heap was trimmed";
  EXPECT_GE(after.fordblks, kFrameBytes) << "the freed block left the heap";
}

}  // namespace
}  // namespace tof::wire
