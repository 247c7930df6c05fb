#pragma once
// Splits bytes in protobuf's length-delimited format (each message prefixed
// by its size as a varint, google/protobuf/util/delimited_message_util.h):
// the layout of a recording, and how the reconstruct_stream target reads
// the messages of one Reconstruct stream.

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

namespace tof::fuzz {

// The messages of `bytes`, in order, as views into it. Stops at the first
// size prefix that is malformed, larger than `max_message_bytes` or runs
// past the end (what follows cannot be framed; *complete is then false).
std::vector<std::string_view> SplitDelimited(std::string_view bytes,
                                             std::size_t max_message_bytes,
                                             bool* complete);

}  // namespace tof::fuzz
