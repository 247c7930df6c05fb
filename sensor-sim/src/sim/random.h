#pragma once
// Fast, reproducible random numbers for the noise model: xoshiro256**
// seeded through SplitMix64 from (seed, frame, stream), so every subpixel
// row of every frame has its own independent stream (thread-count
// independent results).

#include <cmath>
#include <cstdint>
#include <numbers>

namespace tof::sim::internal {

inline std::uint64_t SplitMix64(std::uint64_t* state) {
  std::uint64_t z = (*state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

class Rng final {
 public:
  Rng(std::uint64_t seed, std::uint64_t frame, std::uint64_t stream) {
    std::uint64_t sm = seed;
    std::uint64_t a = SplitMix64(&sm);
    sm = a ^ (frame * 0xD1B54A32D192ED03ULL);
    std::uint64_t b = SplitMix64(&sm);
    sm = b ^ (stream * 0x8CB92BA72F3D8DD7ULL);
    for (auto& s : s_) s = SplitMix64(&sm);
  }

  std::uint64_t Next() {
    const std::uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }

  // Uniform in (0, 1): never exactly 0 (safe for log).
  double Uniform() { return ((Next() >> 11) + 0.5) * 0x1.0p-53; }

  // Standard normal (Marsaglia's polar method: one log and one sqrt per
  // pair; the second value of each pair is kept for the next call).
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * Uniform() - 1.0;
      v = 2.0 * Uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * f;
    has_spare_ = true;
    return u * f;
  }

  // Poisson(mean): exact (Knuth's product method) below kExactPoissonMean,
  // rounded N(mean, mean) above (same mean and variance, relative skew
  // error < 1/sqrt(64)).
  static constexpr double kExactPoissonMean = 64.0;
  double Poisson(double mean) {
    if (!(mean > 0.0)) return 0.0;
    if (mean < kExactPoissonMean) {
      const double limit = std::exp(-mean);
      double product = Uniform();
      double k = 0.0;
      while (product > limit) {
        product *= Uniform();
        k += 1.0;
      }
      return k;
    }
    const double v = std::nearbyint(mean + std::sqrt(mean) * Normal());
    return v < 0.0 ? 0.0 : v;
  }

 private:
  static std::uint64_t Rotl(std::uint64_t x, int k) {
    return (x << k) | (x >> (64 - k));
  }
  std::uint64_t s_[4];
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace tof::sim::internal
