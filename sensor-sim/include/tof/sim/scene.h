#pragma once
// A scene as the sensor sees it, per macro-pixel (all subpixels of one
// macro-pixel see the same scene response):
//  - reflective part: up to kMaxScenePaths discrete paths (depth_m,
//    amplitude), i.e. h(t) = sum_k a_k delta(t - 2 d_k / c);
//  - optional diffuse part: a transient profile per macro-pixel, bins of
//    width bin_width_s, bin b representing delay start_delay_s + (b + 0.5) w
//    (the bin centre), value = amplitude in that bin (same units as path
//    amplitudes). The sensor convolves it with the correlation curve
//    (paper sec. V-D).
// Amplitude 1 is the reference target (SensorConfig::signal_electrons()).
//
// Ground truth: the discrete paths, sorted by increasing depth, with a count
// per macro-pixel, plus for every pixel the first-return depth (nearest
// discrete path, or for a transient-only pixel the first bin above
// kFirstReturnFraction of its peak) and the dominant depth (the strongest
// discrete path, or the peak bin if the transient peak is stronger).

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "tof/frequency_plan.h"
#include "tof/phasor_cube.h"
#include "tof/status.h"

namespace tof::sim {

inline constexpr int kMaxScenePaths = 8;
inline constexpr double kFirstReturnFraction = 0.1;

struct ScenePath {
  double depth_m = 0.0;    // [0, unambiguous range); wraps modulo it otherwise
  double amplitude = 0.0;  // >= 0
};

struct TransientProfiles {
  int bins = 0;
  double bin_width_s = 0.0;
  double start_delay_s = 0.0;
  // [macro_row][macro_col][bin], row-major, >= 0.
  std::vector<float> values;

  double bin_delay_s(int b) const {
    return start_delay_s + (b + 0.5) * bin_width_s;
  }
};

// Per-macro-pixel truth in the planes layout of tof/depth_maps.h.
struct GroundTruth {
  int rows = 0;                          // macro-pixel rows
  int cols = 0;                          // macro-pixel columns
  int max_paths = 0;                     // planes
  std::vector<float> depth_m;            // [path][row][col]; NaN where absent
  std::vector<float> amplitude;          // [path][row][col]; 0 where absent
  std::vector<std::uint8_t> path_count;  // [row][col]
  std::vector<float> first_return_depth_m;  // [row][col]; NaN if no return
  std::vector<float> dominant_depth_m;      // [row][col]; NaN if no return
  bool has_diffuse = false;  // some pixels also receive a transient profile

  std::size_t plane_size() const {
    return static_cast<std::size_t>(rows) * cols;
  }
};

class Scene final {
 public:
  // An empty (black) scene of macro_rows x macro_cols with room for
  // max_paths paths per pixel. Errors: sizes < 1 or > 8192, max_paths
  // outside [1, kMaxScenePaths].
  static StatusOr<Scene> Create(std::string name,
                                int macro_rows,
                                int macro_cols,
                                int max_paths);

  const std::string& name() const { return name_; }
  int rows() const { return rows_; }  // macro-pixel rows
  int cols() const { return cols_; }  // macro-pixel columns
  int max_paths() const { return max_paths_; }
  int pixel_count() const { return rows_ * cols_; }

  // Replaces pixel (r, c)'s discrete paths (sorted by depth here). Errors:
  // out-of-range pixel, more than max_paths paths, non-finite values,
  // negative depth or amplitude.
  Status SetPaths(int r, int c, std::span<const ScenePath> paths);
  // Adds one path to pixel (r, c). Errors as SetPaths.
  Status AddPath(int r, int c, ScenePath path);
  int path_count(int r, int c) const { return counts_[r * cols_ + c]; }
  std::span<const ScenePath> paths(int r, int c) const {
    return {&paths_[static_cast<std::size_t>(r * cols_ + c) * max_paths_],
            static_cast<std::size_t>(counts_[r * cols_ + c])};
  }

  // Attaches the diffuse part. Errors: dimensions differ from the scene's
  // (message gives both), bins < 1, bin width not positive, values not
  // finite or negative (names the first bad pixel and bin).
  Status SetTransient(TransientProfiles transient);
  const std::optional<TransientProfiles>& transient() const {
    return transient_;
  }

  GroundTruth MakeGroundTruth() const;

  // The ideal partial-DFT coefficients of the scene response,
  //   X_l = sum_k a_k exp(-j w_l t_k) + sum_b v_b exp(-j w_l t_b),
  // for every macro-pixel (what an ideal, noise-free sensor decodes to,
  // divided by SensorConfig::signal_electrons()).
  PhasorCube IdealPhasors(const FrequencyPlan& plan) const;

 private:
  Scene(std::string name, int rows, int cols, int max_paths);
  std::string name_;
  int rows_ = 0;
  int cols_ = 0;
  int max_paths_ = 0;
  std::vector<ScenePath> paths_;      // [pixel][max_paths]
  std::vector<std::uint8_t> counts_;  // [pixel]
  std::optional<TransientProfiles> transient_;
};

}  // namespace tof::sim
