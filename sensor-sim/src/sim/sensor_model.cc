#include "tof/sim/sensor_model.h"

#include <algorithm>
#include <cmath>

#include "random.h"
#include "tof/units.h"

namespace tof::sim {
namespace {

// Samples per fundamental period in the correlation lookup tables. Linear
// interpolation error is (2 pi h / K)^2 / 8 of harmonic h's amplitude:
// 2e-8 for the fundamental.
constexpr int kTableSize = 8192;
// Rows per parallel chunk.
constexpr std::size_t kRowGrain = 4;

void ForRows(WorkerPool* pool,
             std::size_t n,
             const std::function<void(std::size_t, std::size_t)>& body) {
  if (pool) {
    pool->ParallelFor(n, kRowGrain, body);
  } else {
    body(0, n);
  }
}

}  // namespace

struct SensorModel::Tables {
  // table[entry][k] = c_l(k T_l / kTableSize), k = 0..kTableSize (wrapped).
  std::vector<std::vector<double>> correlation;
  std::vector<double> frequency_hz;  // per entry
  std::vector<int> tile_entry;       // [tile row][tile col] -> plan entry
  double signal_electrons = 0.0;
  double ambient_per_tap = 0.0;  // e-
  double dark_per_tap = 0.0;     // e-

  // c_l(t) by table lookup, any t.
  double Lookup(int entry, double t) const {
    double u = t * frequency_hz[entry];
    u -= std::floor(u);
    const double x = u * kTableSize;
    int k = static_cast<int>(x);
    if (k >= kTableSize) k = kTableSize - 1;
    const double f = x - k;
    const double* c = correlation[entry].data();
    return c[k] + f * (c[k + 1] - c[k]);
  }
};

StatusOr<SensorModel> SensorModel::Create(SensorConfig config,
                                          CorrelationModel correlation,
                                          NoiseConfig noise) {
  TOF_RETURN_IF_ERROR(config.Validate());
  TOF_RETURN_IF_ERROR(noise.Validate());
  if (!(correlation.plan() == config.plan)) {
    return InvalidArgument(
        "the correlation model's frequency plan differs from the sensor's");
  }
  auto tables = std::make_shared<Tables>();
  const int n = config.plan.size();
  tables->correlation.resize(n);
  tables->frequency_hz.resize(n);
  for (int i = 0; i < n; ++i) {
    const double f = config.plan.frequency_hz(i);
    tables->frequency_hz[i] = f;
    auto& table = tables->correlation[i];
    table.resize(kTableSize + 1);
    for (int k = 0; k <= kTableSize; ++k) {
      table[k] =
          correlation.Evaluate(i, static_cast<double>(k) / kTableSize / f);
    }
  }
  const MosaicTile& tile = config.tile;
  tables->tile_entry.resize(tile.subpixel_count());
  for (int r = 0; r < tile.height(); ++r) {
    for (int c = 0; c < tile.width(); ++c) {
      tables->tile_entry[r * tile.width() + c] =
          config.plan.IndexOf(tile.harmonic_at(r, c));
    }
  }
  tables->signal_electrons = config.signal_electrons();
  tables->ambient_per_tap =
      0.5 * noise.ambient_rate_e_per_s * config.exposure_s;
  tables->dark_per_tap = noise.dark_rate_e_per_s * config.exposure_s;

  // Fixed-pattern noise: one stream per subpixel row, frame index ~0.
  const std::size_t subpixels =
      static_cast<std::size_t>(config.rows) * config.cols;
  auto gain = std::make_shared<std::vector<float>>(2 * subpixels, 1.0f);
  auto offset = std::make_shared<std::vector<float>>(2 * subpixels, 0.0f);
  if (noise.prnu_sigma > 0.0 || noise.dsnu_sigma_electrons > 0.0) {
    for (int r = 0; r < config.rows; ++r) {
      internal::Rng rng(noise.fpn_seed, ~0ULL, static_cast<std::uint64_t>(r));
      for (int c = 0; c < config.cols; ++c) {
        const std::size_t s = static_cast<std::size_t>(r) * config.cols + c;
        for (int tap = 0; tap < 2; ++tap) {
          const double g = 1.0 + noise.prnu_sigma * rng.Normal();
          (*gain)[2 * s + tap] = static_cast<float>(std::max(g, 0.0));
          (*offset)[2 * s + tap] =
              static_cast<float>(noise.dsnu_sigma_electrons * rng.Normal());
        }
      }
    }
  }
  SensorModel model;
  model.config_ = std::make_shared<const SensorConfig>(std::move(config));
  model.correlation_ =
      std::make_shared<const CorrelationModel>(std::move(correlation));
  model.noise_ = std::make_shared<const NoiseConfig>(std::move(noise));
  model.tables_ = std::move(tables);
  model.fpn_gain_ = std::move(gain);
  model.fpn_offset_ = std::move(offset);
  return model;
}

double SensorModel::ExpectedPhasorScale() const {
  const double s = config_->signal_electrons();
  return noise_->output_units == OutputUnits::kAdcCodes
             ? s / noise_->EffectiveAdcGain()
             : s;
}

StatusOr<CleanFrame> SensorModel::RenderClean(const Scene& scene,
                                              WorkerPool* pool) const {
  const SensorConfig& cfg = *config_;
  if (scene.rows() != cfg.macro_rows() || scene.cols() != cfg.macro_cols()) {
    return InvalidArgument(
        "scene '" + scene.name() + "' is " + std::to_string(scene.rows()) +
        "x" + std::to_string(scene.cols()) + " macro-pixels, the sensor has " +
        std::to_string(cfg.macro_rows()) + "x" +
        std::to_string(cfg.macro_cols()) + " (" + std::to_string(cfg.rows) +
        "x" + std::to_string(cfg.cols) + " subpixels / tile " +
        std::to_string(cfg.tile.height()) + "x" +
        std::to_string(cfg.tile.width()) + ")");
  }
  const Tables& tab = *tables_;
  const int n = cfg.plan.size();
  const int th = cfg.tile.height(), tw = cfg.tile.width();

  // Transient kernels: kernel[(entry * 2 + s) * bins + b] = c_l(t_b - s T/4).
  const std::optional<TransientProfiles>& transient = scene.transient();
  const int bins = transient ? transient->bins : 0;
  std::vector<float> kernel;
  // Per-pixel non-zero bin range, to skip empty parts of long profiles.
  std::vector<int> first_bin, last_bin;
  if (transient) {
    kernel.resize(static_cast<std::size_t>(n) * 2 * bins);
    for (int i = 0; i < n; ++i) {
      const double quarter = 0.25 / tab.frequency_hz[i];
      for (int s = 0; s < 2; ++s) {
        for (int b = 0; b < bins; ++b) {
          kernel[(static_cast<std::size_t>(i) * 2 + s) * bins + b] =
              static_cast<float>(correlation_->Evaluate(
                  i, transient->bin_delay_s(b) - s * quarter));
        }
      }
    }
    first_bin.resize(scene.pixel_count());
    last_bin.resize(scene.pixel_count());
    for (int p = 0; p < scene.pixel_count(); ++p) {
      const float* v = &transient->values[static_cast<std::size_t>(p) * bins];
      int lo = 0, hi = bins;
      while (lo < bins && v[lo] == 0.0f) ++lo;
      while (hi > lo && v[hi - 1] == 0.0f) --hi;
      first_bin[p] = lo;
      last_bin[p] = hi;
    }
  }

  CleanFrame clean;
  clean.rows = cfg.rows;
  clean.cols = cfg.cols;
  clean.electrons.resize(static_cast<std::size_t>(cfg.rows) * cfg.cols * 4);
  const bool snr_mode = noise_->target_snr_mode();
  if (snr_mode) clean.noise_sigma.assign(scene.pixel_count(), 0.0f);
  const double to_output = noise_->output_units == OutputUnits::kAdcCodes
                               ? 1.0 / noise_->EffectiveAdcGain()
                               : 1.0;
  const double noise_per_sigma2 =
      cfg.layout == SampleLayout::kFourTap ? 4.0 : 2.0;

  ForRows(
      pool,
      static_cast<std::size_t>(scene.rows()),
      [&](std::size_t begin, std::size_t end) {
        for (std::size_t mr = begin; mr < end; ++mr) {
          for (int mc = 0; mc < scene.cols(); ++mc) {
            const int pixel = static_cast<int>(mr) * scene.cols() + mc;
            const auto paths = scene.paths(static_cast<int>(mr), mc);
            const float* profile =
                transient
                    ? &transient->values[static_cast<std::size_t>(pixel) * bins]
                    : nullptr;
            double profile_sum = 0.0;
            if (profile) {
              for (int b = first_bin[pixel]; b < last_bin[pixel]; ++b) {
                profile_sum += profile[b];
              }
            }
            double power = 0.0;
            for (int tr = 0; tr < th; ++tr) {
              for (int tc = 0; tc < tw; ++tc) {
                const int entry = tab.tile_entry[tr * tw + tc];
                const double quarter = 0.25 / tab.frequency_hz[entry];
                double sum = profile_sum, d0 = 0.0, d1 = 0.0;
                for (const ScenePath& path : paths) {
                  const double t = DepthToDelay(path.depth_m);
                  sum += path.amplitude;
                  d0 += path.amplitude * tab.Lookup(entry, t);
                  d1 += path.amplitude * tab.Lookup(entry, t - quarter);
                }
                if (profile) {
                  const float* k0 =
                      &kernel[(static_cast<std::size_t>(entry) * 2) * bins];
                  const float* k1 = k0 + bins;
                  float acc0 = 0.0f, acc1 = 0.0f;
                  for (int b = first_bin[pixel]; b < last_bin[pixel]; ++b) {
                    acc0 += profile[b] * k0[b];
                    acc1 += profile[b] * k1[b];
                  }
                  d0 += acc0;
                  d1 += acc1;
                }
                const double s_half = 0.5 * tab.signal_electrons;
                const double photo[4] = {s_half * (sum + d0),
                                         s_half * (sum - d0),
                                         s_half * (sum + d1),
                                         s_half * (sum - d1)};
                const int r = static_cast<int>(mr) * th + tr;
                const int c = mc * tw + tc;
                const std::size_t sub =
                    static_cast<std::size_t>(r) * cfg.cols + c;
                const float* g = &(*fpn_gain_)[2 * sub];
                const float* o = &(*fpn_offset_)[2 * sub];
                float* out = &clean.electrons[sub * 4];
                double e[4];
                for (int k = 0; k < 4; ++k) {
                  const int tap = k & 1;  // A0, B0, A1, B1
                  e[k] = g[tap] * (photo[k] + tab.ambient_per_tap) +
                         tab.dark_per_tap + o[tap];
                  out[k] = static_cast<float>(e[k]);
                }
                if (snr_mode) {
                  const double re = (e[0] - e[1]) * to_output;
                  const double im = (e[3] - e[2]) * to_output;
                  power += re * re + im * im;
                }
              }
            }
            if (snr_mode) {
              power /= th * tw;
              const double snr = std::pow(10.0, noise_->target_snr_db / 10.0);
              clean.noise_sigma[pixel] = static_cast<float>(
                  std::sqrt(power / (noise_per_sigma2 * snr)));
            }
          }
        }
      });
  return clean;
}

Status SensorModel::Finish(const CleanFrame& clean,
                           std::uint64_t frame_index,
                           std::vector<float>* samples,
                           WorkerPool* pool) const {
  const SensorConfig& cfg = *config_;
  const NoiseConfig& nz = *noise_;
  if (clean.rows != cfg.rows || clean.cols != cfg.cols ||
      clean.electrons.size() !=
          static_cast<std::size_t>(cfg.rows) * cfg.cols * 4) {
    return InvalidArgument("clean frame is " + std::to_string(clean.rows) +
                           "x" + std::to_string(clean.cols) + ", the sensor " +
                           std::to_string(cfg.rows) + "x" +
                           std::to_string(cfg.cols));
  }
  const bool snr_mode = nz.target_snr_mode();
  if (snr_mode &&
      clean.noise_sigma.size() !=
          static_cast<std::size_t>(cfg.macro_rows()) * cfg.macro_cols()) {
    return InvalidArgument(
        "clean frame lacks the target-SNR noise levels (render it with this "
        "sensor model)");
  }
  const bool differential = cfg.layout == SampleLayout::kDifferential;
  const int per = differential ? 2 : 4;
  samples->resize(static_cast<std::size_t>(cfg.rows) * cfg.cols * per);
  const bool adc = nz.output_units == OutputUnits::kAdcCodes;
  const double gain = adc ? nz.EffectiveAdcGain() : 1.0;
  const double top_code = std::ldexp(1.0, nz.adc_bits) - 1.0;
  const double half_code = std::ldexp(1.0, nz.adc_bits - 1);
  const double full_well = nz.full_well_electrons;
  const double read_sigma = nz.read_noise_electrons;
  const double diff_read_sigma = std::sqrt(2.0) * read_sigma;
  const int tw = cfg.tile.width(), th = cfg.tile.height();

  ForRows(
      pool,
      static_cast<std::size_t>(cfg.rows),
      [&](std::size_t begin, std::size_t end) {
        for (std::size_t r = begin; r < end; ++r) {
          internal::Rng rng(nz.seed, frame_index, r);
          const float* in = &clean.electrons[r * cfg.cols * 4];
          float* out = samples->data() + r * cfg.cols * per;
          for (int c = 0; c < cfg.cols; ++c, in += 4, out += per) {
            double e[4];
            bool read_noise_added = false;
            if (!snr_mode && nz.shot_noise && !differential) {
              // Fast path: where Poisson is in its normal regime and clipping
              // is out of reach (6 sigma), shot and read noise are one Gaussian
              // of variance mu + read^2 (the same distribution up to the 1/12
              // e-^2 of rounding to whole electrons).
              bool fast = true;
              for (int k = 0; k < 4; ++k) {
                const double mu = in[k];
                fast &=
                    mu >= internal::Rng::kExactPoissonMean &&
                    (full_well <= 0.0 || mu + 6.0 * std::sqrt(mu) < full_well);
              }
              if (fast) {
                for (int k = 0; k < 4; ++k) {
                  const double mu = in[k];
                  e[k] = mu +
                         std::sqrt(mu + read_sigma * read_sigma) * rng.Normal();
                }
                read_noise_added = true;
              }
            }
            if (!read_noise_added) {
              for (int k = 0; k < 4; ++k) {
                double v = in[k];
                if (!snr_mode && nz.shot_noise) v = rng.Poisson(v);
                if (full_well > 0.0) v = std::clamp(v, 0.0, full_well);
                e[k] = v;
              }
            }
            const double sigma =
                snr_mode
                    ? clean.noise_sigma[(r / th) * cfg.macro_cols() + c / tw]
                    : 0.0;
            if (!differential) {
              for (int k = 0; k < 4; ++k) {
                double v;
                if (snr_mode) {
                  v = e[k] / gain + (sigma > 0 ? sigma * rng.Normal() : 0.0);
                } else {
                  v = (read_sigma > 0 && !read_noise_added
                           ? e[k] + read_sigma * rng.Normal()
                           : e[k]) /
                      gain;
                }
                if (adc) v = std::clamp(std::nearbyint(v), 0.0, top_code);
                out[k] = static_cast<float>(v);
              }
            } else {
              for (int s = 0; s < 2; ++s) {
                double d = e[2 * s] - e[2 * s + 1];
                double v;
                if (snr_mode) {
                  v = d / gain + (sigma > 0 ? sigma * rng.Normal() : 0.0);
                } else {
                  if (read_sigma > 0) d += diff_read_sigma * rng.Normal();
                  v = d / gain;
                }
                if (adc) {
                  v = std::clamp(
                      std::nearbyint(v), -half_code, half_code - 1.0);
                }
                out[s] = static_cast<float>(v);
              }
            }
          }
        }
      });
  return Status::Ok();
}

StatusOr<Frame> SensorModel::Render(const Scene& scene,
                                    std::uint64_t frame_index,
                                    WorkerPool* pool) const {
  StatusOr<CleanFrame> clean = RenderClean(scene, pool);
  if (!clean.ok()) return clean.status();
  Frame frame;
  frame.rows = config_->rows;
  frame.cols = config_->cols;
  frame.layout = config_->layout;
  TOF_RETURN_IF_ERROR(Finish(*clean, frame_index, &frame.samples, pool));
  return frame;
}

}  // namespace tof::sim
