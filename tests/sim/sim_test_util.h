#pragma once
// Shared helpers for the simulator tests.

#include <random>

#include "tof/sim/builtin_scenes.h"
#include "tof/sim/sensor_model.h"

namespace tof::sim::testing {

// A small sensor (rows x cols subpixels, default plan and tile).
inline SensorConfig SmallConfig(int rows = 16,
                                int cols = 16,
                                SampleLayout layout = SampleLayout::kFourTap) {
  SensorConfig config;
  config.rows = rows;
  config.cols = cols;
  config.layout = layout;
  return config;
}

inline SensorModel MakeModel(const SensorConfig& config,
                             const CorrelationModel& correlation,
                             const NoiseConfig& noise) {
  auto model = SensorModel::Create(config, correlation, noise);
  if (!model.ok()) std::abort();
  return std::move(model).value();
}

// One to three random paths per macro-pixel, depths in [0.5, 36] m at least
// 1.5 m apart, amplitudes in [0.2, 1].
inline Scene RandomScene(int macro_rows, int macro_cols, std::uint32_t seed) {
  Scene scene = Scene::Create("random", macro_rows, macro_cols, 3).value();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> depth(0.5, 36.0), amp(0.2, 1.0);
  std::uniform_int_distribution<int> count(1, 3);
  for (int r = 0; r < macro_rows; ++r) {
    for (int c = 0; c < macro_cols; ++c) {
      std::vector<ScenePath> paths;
      const int n = count(rng);
      while (static_cast<int>(paths.size()) < n) {
        const double d = depth(rng);
        bool far = true;
        for (const auto& p : paths) far &= std::abs(p.depth_m - d) > 1.5;
        if (far) paths.push_back({d, amp(rng)});
      }
      if (!scene.SetPaths(r, c, paths).ok()) std::abort();
    }
  }
  return scene;
}

inline Scene PlaneScene(int macro_rows,
                        int macro_cols,
                        double depth_m,
                        double amplitude = 1.0) {
  Scene scene = Scene::Create("plane", macro_rows, macro_cols, 1).value();
  const ScenePath path{depth_m, amplitude};
  for (int r = 0; r < macro_rows; ++r) {
    for (int c = 0; c < macro_cols; ++c) {
      if (!scene.SetPaths(r, c, {&path, 1}).ok()) std::abort();
    }
  }
  return scene;
}

}  // namespace tof::sim::testing
