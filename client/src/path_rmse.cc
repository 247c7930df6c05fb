#include "tof/client/path_rmse.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace tof::client {
namespace {

// Matches every entry of `shorter` to a distinct entry of `longer`,
// order-preserving, minimising the summed squared error. Returns for each
// index of `shorter` the index into `longer`. Dynamic programme over
// cost[i][j] = best cost of matching shorter[0..i) into longer[0..j).
std::vector<int> MatchShorterIntoLonger(std::span<const double> shorter,
                                        std::span<const double> longer,
                                        double range_m,
                                        bool shorter_is_estimate) {
  const std::size_t m = shorter.size();
  const std::size_t n = longer.size();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> cost((m + 1) * (n + 1), kInf);
  auto at = [&](std::size_t i, std::size_t j) -> double& {
    return cost[i * (n + 1) + j];
  };
  for (std::size_t j = 0; j <= n; ++j) at(0, j) = 0;
  for (std::size_t i = 1; i <= m; ++i) {
    for (std::size_t j = i; j <= n; ++j) {
      const double e =
          shorter_is_estimate
              ? WrappedDepthError(shorter[i - 1], longer[j - 1], range_m)
              : WrappedDepthError(longer[j - 1], shorter[i - 1], range_m);
      const double take = at(i - 1, j - 1) + e * e;
      const double skip = at(i, j - 1);
      at(i, j) = std::min(take, skip);
    }
  }
  std::vector<int> match(m, -1);
  std::size_t i = m;
  std::size_t j = n;
  while (i > 0) {
    // Prefer skipping when it is exactly as good only if the skip is valid.
    if (j > i && at(i, j - 1) <= at(i, j)) {
      --j;
    } else {
      match[i - 1] = static_cast<int>(j - 1);
      --i;
      --j;
    }
  }
  return match;
}

}  // namespace

Status ValidateDepthPlanes(const DepthPlanesView& view, std::string_view what) {
  if (view.rows < 1 || view.cols < 1 || view.paths < 0) {
    return InvalidArgument(std::string(what) + ": shape [" +
                           std::to_string(view.paths) + "][" +
                           std::to_string(view.rows) + "][" +
                           std::to_string(view.cols) + "] is not valid");
  }
  const std::size_t expected = static_cast<std::size_t>(view.paths) *
                               static_cast<std::size_t>(view.rows) *
                               static_cast<std::size_t>(view.cols);
  if (view.depth_m.size() != expected) {
    return InvalidArgument(
        std::string(what) + ": " + std::to_string(view.depth_m.size()) +
        " depth values for shape [" + std::to_string(view.paths) + "][" +
        std::to_string(view.rows) + "][" + std::to_string(view.cols) +
        "] (expected " + std::to_string(expected) + ")");
  }
  return Status::Ok();
}

double WrappedDepthError(double estimate_m, double truth_m, double range_m) {
  double e = estimate_m - truth_m;
  if (range_m > 0) {
    e -= range_m * std::floor(e / range_m + 0.5);
  }
  return e;
}

std::vector<int> MatchPaths(std::span<const double> truth,
                            std::span<const double> estimate,
                            double range_m) {
  if (truth.size() <= estimate.size()) {
    return MatchShorterIntoLonger(truth,
                                  estimate,
                                  range_m,
                                  /*shorter_is_estimate=*/false);
  }
  const std::vector<int> estimate_to_truth = MatchShorterIntoLonger(
      estimate, truth, range_m, /*shorter_is_estimate=*/true);
  std::vector<int> truth_to_estimate(truth.size(), -1);
  for (std::size_t k = 0; k < estimate_to_truth.size(); ++k) {
    truth_to_estimate[estimate_to_truth[k]] = static_cast<int>(k);
  }
  return truth_to_estimate;
}

Status PathRmseAccumulator::Add(const DepthPlanesView& truth,
                                const DepthPlanesView& estimate) {
  TOF_RETURN_IF_ERROR(ValidateDepthPlanes(truth, "ground truth"));
  TOF_RETURN_IF_ERROR(ValidateDepthPlanes(estimate, "estimate"));
  if (truth.rows != estimate.rows || truth.cols != estimate.cols) {
    return InvalidArgument(
        "estimate is " + std::to_string(estimate.rows) + "x" +
        std::to_string(estimate.cols) + " macro-pixels, ground truth " +
        std::to_string(truth.rows) + "x" + std::to_string(truth.cols));
  }
  if (sums_.size() < static_cast<std::size_t>(truth.paths)) {
    sums_.resize(truth.paths);
  }
  const std::size_t plane = static_cast<std::size_t>(truth.rows) * truth.cols;
  std::vector<double> g;
  std::vector<double> e;
  for (std::size_t p = 0; p < plane; ++p) {
    g.clear();
    e.clear();
    for (int k = 0; k < truth.paths; ++k) {
      const float d = truth.depth_m[k * plane + p];
      if (!std::isnan(d)) g.push_back(d);
    }
    for (int k = 0; k < estimate.paths; ++k) {
      const float d = estimate.depth_m[k * plane + p];
      if (!std::isnan(d)) e.push_back(d);
    }
    std::sort(g.begin(), g.end());
    std::sort(e.begin(), e.end());
    const std::vector<int> match = MatchPaths(g, e, range_m_);
    std::size_t matched = 0;
    for (std::size_t k = 0; k < g.size(); ++k) {
      Sums& s = sums_[k];
      if (match[k] < 0) {
        ++s.missing;
        continue;
      }
      ++matched;
      const double err = WrappedDepthError(e[match[k]], g[k], range_m_);
      s.sum_sq += err * err;
      s.max_abs = std::max(s.max_abs, std::abs(err));
      ++s.pixels;
    }
    spurious_ += e.size() - matched;
  }
  ++frames_;
  return Status::Ok();
}

RmseReport PathRmseAccumulator::Report() const {
  RmseReport out;
  out.frames = frames_;
  out.spurious = spurious_;
  for (std::size_t k = 0; k < sums_.size(); ++k) {
    PathRmse r;
    r.path = static_cast<int>(k);
    r.pixels = sums_[k].pixels;
    r.missing = sums_[k].missing;
    r.max_abs_error_m = sums_[k].max_abs;
    r.rmse_m = r.pixels > 0
                   ? std::sqrt(sums_[k].sum_sq / static_cast<double>(r.pixels))
                   : std::numeric_limits<double>::quiet_NaN();
    out.paths.push_back(r);
  }
  return out;
}

std::string FormatRmseLines(const RmseReport& report) {
  std::string out;
  char line[256];
  for (const PathRmse& r : report.paths) {
    if (std::isnan(r.rmse_m)) {
      std::snprintf(line,
                    sizeof(line),
                    "rmse path=%d m=nan pixels=%zu missing=%zu max_abs_m=nan\n",
                    r.path + 1,
                    r.pixels,
                    r.missing);
    } else {
      std::snprintf(line,
                    sizeof(line),
                    "rmse path=%d m=%.6f pixels=%zu missing=%zu "
                    "max_abs_m=%.6f\n",
                    r.path + 1,
                    r.rmse_m,
                    r.pixels,
                    r.missing,
                    r.max_abs_error_m);
    }
    out += line;
  }
  std::snprintf(line,
                sizeof(line),
                "rmse spurious=%zu frames=%zu\n",
                report.spurious,
                report.frames);
  out += line;
  return out;
}

}  // namespace tof::client
