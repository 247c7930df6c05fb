#include "tof/sim/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "tof/units.h"

namespace tof::sim {
namespace {

constexpr int kMaxSceneDimension = 8192;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

}  // namespace

Scene::Scene(std::string name, int rows, int cols, int max_paths)
    : name_(std::move(name)),
      rows_(rows),
      cols_(cols),
      max_paths_(max_paths),
      paths_(static_cast<std::size_t>(rows) * cols * max_paths),
      counts_(static_cast<std::size_t>(rows) * cols, 0) {}

StatusOr<Scene> Scene::Create(std::string name,
                              int macro_rows,
                              int macro_cols,
                              int max_paths) {
  if (macro_rows < 1 || macro_rows > kMaxSceneDimension || macro_cols < 1 ||
      macro_cols > kMaxSceneDimension) {
    return InvalidArgument("scene size " + std::to_string(macro_rows) + "x" +
                           std::to_string(macro_cols) +
                           " macro-pixels outside [1, 8192]");
  }
  if (max_paths < 1 || max_paths > kMaxScenePaths) {
    return InvalidArgument("scene max_paths " + std::to_string(max_paths) +
                           " outside [1, " + std::to_string(kMaxScenePaths) +
                           "]");
  }
  return Scene(std::move(name), macro_rows, macro_cols, max_paths);
}

Status Scene::SetPaths(int r, int c, std::span<const ScenePath> paths) {
  if (r < 0 || r >= rows_ || c < 0 || c >= cols_) {
    return InvalidArgument("pixel (" + std::to_string(r) + ", " +
                           std::to_string(c) + ") outside the " +
                           std::to_string(rows_) + "x" + std::to_string(cols_) +
                           " scene");
  }
  if (static_cast<int>(paths.size()) > max_paths_) {
    return InvalidArgument("pixel (" + std::to_string(r) + ", " +
                           std::to_string(c) +
                           "): " + std::to_string(paths.size()) +
                           " paths, at most " + std::to_string(max_paths_));
  }
  for (const ScenePath& p : paths) {
    if (!std::isfinite(p.depth_m) || p.depth_m < 0.0 ||
        !std::isfinite(p.amplitude) || p.amplitude < 0.0) {
      return InvalidArgument(
          "pixel (" + std::to_string(r) + ", " + std::to_string(c) +
          "): path depth " + std::to_string(p.depth_m) + " m, amplitude " +
          std::to_string(p.amplitude) + " must be finite and >= 0");
    }
  }
  const std::size_t pixel = static_cast<std::size_t>(r) * cols_ + c;
  ScenePath* out = &paths_[pixel * max_paths_];
  std::copy(paths.begin(), paths.end(), out);
  std::sort(
      out, out + paths.size(), [](const ScenePath& a, const ScenePath& b) {
        return a.depth_m < b.depth_m;
      });
  counts_[pixel] = static_cast<std::uint8_t>(paths.size());
  return Status::Ok();
}

Status Scene::AddPath(int r, int c, ScenePath path) {
  if (r < 0 || r >= rows_ || c < 0 || c >= cols_) {
    return InvalidArgument("pixel (" + std::to_string(r) + ", " +
                           std::to_string(c) + ") outside the scene");
  }
  std::vector<ScenePath> all(paths(r, c).begin(), paths(r, c).end());
  all.push_back(path);
  return SetPaths(r, c, all);
}

Status Scene::SetTransient(TransientProfiles transient) {
  if (transient.bins < 1) {
    return InvalidArgument("transient profile needs at least 1 bin");
  }
  if (!std::isfinite(transient.bin_width_s) || transient.bin_width_s <= 0.0) {
    return InvalidArgument("transient bin width " +
                           std::to_string(transient.bin_width_s) +
                           " s must be positive and finite");
  }
  if (!std::isfinite(transient.start_delay_s)) {
    return InvalidArgument("transient start delay is not finite");
  }
  const std::size_t expected =
      static_cast<std::size_t>(rows_) * cols_ * transient.bins;
  if (transient.values.size() != expected) {
    return InvalidArgument(
        "transient profiles have " + std::to_string(transient.values.size()) +
        " values, the " + std::to_string(rows_) + "x" + std::to_string(cols_) +
        " scene with " + std::to_string(transient.bins) + " bins needs " +
        std::to_string(expected));
  }
  for (std::size_t i = 0; i < transient.values.size(); ++i) {
    const float v = transient.values[i];
    if (!std::isfinite(v) || v < 0.0f) {
      const std::size_t pixel = i / transient.bins;
      return InvalidArgument(
          "transient value at pixel (" + std::to_string(pixel / cols_) + ", " +
          std::to_string(pixel % cols_) + ") bin " +
          std::to_string(i % transient.bins) + " is " + std::to_string(v) +
          "; values must be finite and >= 0");
    }
  }
  transient_ = std::move(transient);
  return Status::Ok();
}

GroundTruth Scene::MakeGroundTruth() const {
  GroundTruth truth;
  truth.rows = rows_;
  truth.cols = cols_;
  truth.max_paths = max_paths_;
  truth.has_diffuse = transient_.has_value();
  const std::size_t plane = truth.plane_size();
  truth.depth_m.assign(plane * max_paths_, kNaN);
  truth.amplitude.assign(plane * max_paths_, 0.0f);
  truth.path_count.assign(counts_.begin(), counts_.end());
  truth.first_return_depth_m.assign(plane, kNaN);
  truth.dominant_depth_m.assign(plane, kNaN);
  for (std::size_t p = 0; p < plane; ++p) {
    const ScenePath* paths = &paths_[p * max_paths_];
    double first = std::numeric_limits<double>::infinity();
    double dominant = kNaN;
    double strongest = 0.0;
    for (int k = 0; k < counts_[p]; ++k) {
      truth.depth_m[k * plane + p] = static_cast<float>(paths[k].depth_m);
      truth.amplitude[k * plane + p] = static_cast<float>(paths[k].amplitude);
      if (paths[k].amplitude > 0.0) {
        first = std::min(first, paths[k].depth_m);
        if (paths[k].amplitude > strongest) {
          strongest = paths[k].amplitude;
          dominant = paths[k].depth_m;
        }
      }
    }
    if (transient_) {
      const float* v = &transient_->values[p * transient_->bins];
      int peak = 0;
      for (int b = 1; b < transient_->bins; ++b) {
        if (v[b] > v[peak]) peak = b;
      }
      if (v[peak] > 0.0f) {
        if (v[peak] > strongest) {
          dominant = DelayToDepth(transient_->bin_delay_s(peak));
        }
        for (int b = 0; b < transient_->bins; ++b) {
          if (v[b] >= kFirstReturnFraction * v[peak]) {
            first = std::min(first, DelayToDepth(transient_->bin_delay_s(b)));
            break;
          }
        }
      }
    }
    if (std::isfinite(first)) {
      truth.first_return_depth_m[p] = static_cast<float>(first);
    }
    truth.dominant_depth_m[p] = static_cast<float>(dominant);
  }
  return truth;
}

PhasorCube Scene::IdealPhasors(const FrequencyPlan& plan) const {
  PhasorCube cube;
  cube.rows = rows_;
  cube.cols = cols_;
  const int n = plan.size();
  cube.data = PhasorMatrix::Zero(n, pixel_count());
  // Per-bin phasors of the transient grid, shared by every pixel.
  std::vector<Complex> bin_phasor;
  if (transient_) {
    bin_phasor.resize(static_cast<std::size_t>(n) * transient_->bins);
    for (int b = 0; b < transient_->bins; ++b) {
      const double t = transient_->bin_delay_s(b);
      for (int i = 0; i < n; ++i) {
        bin_phasor[static_cast<std::size_t>(b) * n + i] =
            std::polar(1.0, -plan.angular_frequency(i) * t);
      }
    }
  }
  for (int p = 0; p < pixel_count(); ++p) {
    auto x = cube.data.col(p);
    const ScenePath* paths = &paths_[static_cast<std::size_t>(p) * max_paths_];
    for (int k = 0; k < counts_[p]; ++k) {
      const double t = DepthToDelay(paths[k].depth_m);
      for (int i = 0; i < n; ++i) {
        x(i) += std::polar(paths[k].amplitude, -plan.angular_frequency(i) * t);
      }
    }
    if (transient_) {
      const float* v =
          &transient_->values[static_cast<std::size_t>(p) * transient_->bins];
      for (int b = 0; b < transient_->bins; ++b) {
        if (v[b] == 0.0f) continue;
        const Complex* ph = &bin_phasor[static_cast<std::size_t>(b) * n];
        for (int i = 0; i < n; ++i) x(i) += static_cast<double>(v[b]) * ph[i];
      }
    }
  }
  return cube;
}

}  // namespace tof::sim
