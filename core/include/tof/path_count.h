#pragma once
// Path-count estimation from the singular values of the (forward-backward)
// Hankel matrix of a pixel's coefficients.
//
// Rule: with singular values s_1 >= s_2 >= ..., the estimated count is the
// number of s_i with s_i > threshold * s_1, capped at max_paths, at least 1
// (0 when s_1 == 0, i.e. no signal). Noise-free, a pixel with P paths has
// exactly P non-zero singular values; s_P / s_1 scales with the weakest
// path's relative amplitude, so the default threshold 0.05 keeps paths down
// to about 5 % of the strongest, the resolvability limit the paper reports
// (sec. V-B).

#include <span>

namespace tof {

inline constexpr double kDefaultPathCountThreshold = 0.05;

int EstimatePathCount(std::span<const double> singular_values_descending,
                      int max_paths,
                      double threshold = kDefaultPathCountThreshold);

}  // namespace tof
