#pragma once
// What one fuzz input may cost, so that no input runs longer than 1 s
// (-timeout=1) or grows past 2 GiB (-rss_limit_mb=2048) under ASan+UBSan.
//
// The reconstruction targets first apply exactly the limits a tof-server
// started with default flags enforces (ServerSessionLimits, built the way
// tof_server.cc builds them); the caps below only narrow further what
// reaches the pipeline (a config over them is opened but not run), they
// never let through what the server refuses.

#include <cstddef>
#include <cstdint>

namespace tof::fuzz {

// Macro-pixels per frame (e.g. 16 x 16 subpixels with the 4 x 4 tile).
inline constexpr std::int64_t kMaxFuzzMacroPixels = 64;
// Subpixels per frame, whatever the tile (a 1 x 1 tile makes every
// subpixel a macro-pixel).
inline constexpr std::int64_t kMaxFuzzSubpixels = 32 * 32;
// Cadzow denoising per frame, macro-pixels x iterations (an SVD each).
inline constexpr std::int64_t kMaxFuzzCadzowPixelIterations = 64 * 15;
// Frames reconstructed per input (a stream may carry more; they are parsed
// and validated, not run).
inline constexpr int kMaxFuzzFramesRun = 4;
// Largest single message of a delimited stream, as the server's default
// --max-message-bytes (64 MiB); libFuzzer's -max_len keeps inputs far below.
inline constexpr std::size_t kMaxFuzzMessageBytes = 64u << 20;

}  // namespace tof::fuzz
