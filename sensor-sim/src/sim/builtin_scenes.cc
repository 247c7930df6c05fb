#include "tof/sim/builtin_scenes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "tof/io/npy.h"
#include "tof/units.h"

namespace tof::sim {
namespace {

// A rectangle of the image in fractions of its height and width.
struct Rect {
  double top, left, bottom, right;
  bool Contains(int r, int c, int rows, int cols) const {
    const double y = (r + 0.5) / rows, x = (c + 0.5) / cols;
    return y >= top && y < bottom && x >= left && x < right;
  }
};

// Fig. 11-like: two patches with an extra near layer.
constexpr std::array<Rect, 2> kTwoBounceRects = {Rect{0.15, 0.10, 0.45, 0.40},
                                                 Rect{0.55, 0.55, 0.85, 0.90}};
// Fig. 14-like: one wide patch with two extra layers.
constexpr Rect kThreeBounceRect = {0.25, 0.10, 0.75, 0.90};

// Corner scene discretisation.
constexpr int kCornerPatchesAlong = 48;      // per wall, horizontally
constexpr int kCornerPatchesUp = 64;         // per wall, vertically
constexpr double kCornerBinWidthS = 50e-12;  // 7.5 mm of depth

Status CheckDepth(const char* what, double depth_m, double range_m) {
  if (!std::isfinite(depth_m) || depth_m < 0.0 || depth_m >= range_m) {
    return InvalidArgument(std::string(what) + " " + std::to_string(depth_m) +
                           " m outside [0, " + std::to_string(range_m) + ") m");
  }
  return Status::Ok();
}

double Background(const SceneOptions& o, double x_fraction) {
  return o.background_min_m +
         (o.background_max_m - o.background_min_m) * x_fraction;
}

struct Vec3 {
  double x, y, z;
  Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  double Dot(const Vec3& o) const { return x * o.x + y * o.y + z * o.z; }
  double Norm() const { return std::sqrt(Dot(*this)); }
};

// The corner: camera (and light source) at the origin looking along +z;
// wall L is the plane z = D + x (x <= 0), wall R the plane z = D - x
// (x >= 0); they meet in the vertical line x = 0, z = D, the farthest
// point of the scene (a concave room corner seen from its middle).
// Both are Lambertian with albedo rho. Pixel (r, c) looks along
// (u, v, 1), u = tan(fov/2) (2 (c + 0.5) / cols - 1), v likewise with the
// vertical half-angle from the aspect ratio (v positive up).
//
// Direct return: radiance rho E / pi with E = I cos(theta_i) / |p|^2, so
// amplitude ~ cos(theta_i) / |p|^2; normalised to 1 where the optical axis
// meets the corner.
// One-bounce diffuse inter-reflection: light reaching patch q of the other
// wall re-radiates to p; relative to p's direct return it adds
//   rho (E_q / E_p) cos(theta_q) cos(theta_p) A_q / (pi |p - q|^2 + A_q)
// (the disc approximation of the point-to-patch form factor, which stays
// finite next to the corner line)
// at path length |q| + |q - p| + |p| (patches of the illuminated cone only;
// the two walls always see each other; higher orders are neglected - they
// are ~rho times weaker again).
Status MakeCorner(const SceneOptions& o, Scene* scene) {
  const int rows = scene->rows(), cols = scene->cols();
  const double d = o.corner_depth_m;
  const double tan_u =
      std::tan(0.5 * o.corner_fov_deg * std::numbers::pi / 180);
  const double tan_v = tan_u * rows / cols;
  const double inv_sqrt2 = 1.0 / std::sqrt(2.0);
  const Vec3 normal_l{inv_sqrt2, 0.0, -inv_sqrt2};
  const Vec3 normal_r{-inv_sqrt2, 0.0, -inv_sqrt2};
  // Horizontal extent of each wall inside the field of view.
  const double x_max = d * tan_u / (1.0 + tan_u);
  const double y_max = tan_v * d;

  struct Patch {
    Vec3 centre;
    double area;
    double irradiance;  // I = 1: cos(theta_src) / |q|^2, 0 outside the cone
    int wall;           // 0 = L, 1 = R
  };
  std::vector<Patch> patches;
  for (int wall = 0; wall < 2; ++wall) {
    const Vec3 n = wall == 0 ? normal_l : normal_r;
    for (int i = 0; i < kCornerPatchesAlong; ++i) {
      const double ax = (i + 0.5) / kCornerPatchesAlong * x_max;
      const double x = wall == 0 ? -ax : ax;
      const double z = d - ax;
      for (int j = 0; j < kCornerPatchesUp; ++j) {
        const double y = ((j + 0.5) / kCornerPatchesUp * 2.0 - 1.0) * y_max;
        Patch p;
        p.centre = {x, y, z};
        p.area = (x_max / kCornerPatchesAlong) * std::sqrt(2.0) *
                 (2.0 * y_max / kCornerPatchesUp);
        p.wall = wall;
        const double dist = p.centre.Norm();
        const double cos_src = -(p.centre.Dot(n)) / dist;
        const bool lit = std::abs(x / z) <= tan_u && std::abs(y / z) <= tan_v;
        p.irradiance = lit ? cos_src / (dist * dist) : 0.0;
        patches.push_back(p);
      }
    }
  }
  // Direct geometry per pixel, and the longest indirect path.
  struct Hit {
    Vec3 p;
    int wall;
  };
  std::vector<Hit> hits(static_cast<std::size_t>(rows) * cols);
  double longest = 0.0, shortest = 1e300;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const double u = tan_u * (2.0 * (c + 0.5) / cols - 1.0);
      const double v = tan_v * (1.0 - 2.0 * (r + 0.5) / rows);
      const int wall = u < 0.0 ? 0 : 1;
      const double z = d / (1.0 + std::abs(u));
      hits[r * cols + c] = {{u * z, v * z, z}, wall};
    }
  }
  for (const Hit& h : hits) {
    for (const Patch& q : patches) {
      if (q.wall == h.wall) continue;
      const double len = q.centre.Norm() + (q.centre - h.p).Norm() + h.p.Norm();
      longest = std::max(longest, len);
      shortest = std::min(shortest, len);
    }
  }
  TransientProfiles transient;
  transient.bin_width_s = kCornerBinWidthS;
  // Bins cover the indirect path lengths only (the direct path is exact).
  const double first_delay = shortest / kSpeedOfLightMps;
  transient.start_delay_s =
      std::floor(first_delay / kCornerBinWidthS) * kCornerBinWidthS;
  transient.bins = static_cast<int>(std::ceil(
                       (longest / kSpeedOfLightMps - transient.start_delay_s) /
                       kCornerBinWidthS)) +
                   1;
  transient.values.assign(
      static_cast<std::size_t>(rows) * cols * transient.bins, 0.0f);
  const double centre_cos = inv_sqrt2;  // at the corner line, |p| = D
  const double direct_norm = (d * d) / centre_cos;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const Hit& h = hits[r * cols + c];
      const Vec3 n = h.wall == 0 ? normal_l : normal_r;
      const double dist = h.p.Norm();
      const double cos_p_src = -(h.p.Dot(n)) / dist;
      const double e_p = cos_p_src / (dist * dist);
      const double direct = e_p * direct_norm;
      TOF_RETURN_IF_ERROR(scene->SetPaths(
          r, c, std::array<ScenePath, 1>{ScenePath{dist, direct}}));
      float* profile =
          &transient.values[(static_cast<std::size_t>(r) * cols + c) *
                            transient.bins];
      for (const Patch& q : patches) {
        if (q.wall == h.wall || q.irradiance == 0.0) continue;
        const Vec3 qn = q.wall == 0 ? normal_l : normal_r;
        const Vec3 pq = q.centre - h.p;  // from p to q
        const double len = pq.Norm();
        const double cos_p = pq.Dot(n) / len;
        const double cos_q = -(pq.Dot(qn)) / len;
        if (cos_p <= 0.0 || cos_q <= 0.0) continue;
        // Differential-area-to-disc form factor (Wallace et al. 1989):
        // bounded where the walls meet, unlike cos cos A / (pi r^2).
        const double relative = o.corner_albedo * (q.irradiance / e_p) * cos_q *
                                cos_p * q.area /
                                (std::numbers::pi * len * len + q.area);
        const double delay = (q.centre.Norm() + len + dist) / kSpeedOfLightMps;
        const int bin = static_cast<int>((delay - transient.start_delay_s) /
                                         kCornerBinWidthS);
        if (bin >= 0 && bin < transient.bins) {
          profile[bin] += static_cast<float>(direct * relative);
        }
      }
    }
  }
  return scene->SetTransient(std::move(transient));
}

}  // namespace

const std::vector<std::string>& BuiltinSceneNames() {
  static const std::vector<std::string> names = {
      "plane", "ramp", "two-bounce", "three-bounce", "corner"};
  return names;
}

StatusOr<Scene> MakeBuiltinScene(const std::string& name,
                                 const SceneOptions& o) {
  const auto& names = BuiltinSceneNames();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    return InvalidArgument("unknown scene '" + name + "' (built-in scenes: " +
                           known + "; transient cubes load from .npy)");
  }
  if (!std::isfinite(o.base_frequency_hz) || o.base_frequency_hz <= 0.0) {
    return InvalidArgument("base frequency must be positive");
  }
  const double range = UnambiguousRange(o.base_frequency_hz);
  const int rows = o.macro_rows, cols = o.macro_cols;
  if (rows < 1 || cols < 1) {
    return InvalidArgument("scene size " + std::to_string(rows) + "x" +
                           std::to_string(cols) + " must be positive");
  }
  if (name == "plane") {
    TOF_RETURN_IF_ERROR(CheckDepth("plane depth", o.plane_depth_m, range));
    StatusOr<Scene> scene = Scene::Create(name, rows, cols, 1);
    if (!scene.ok()) return scene;
    const ScenePath path{o.plane_depth_m, 1.0};
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        TOF_RETURN_IF_ERROR(scene->SetPaths(r, c, {&path, 1}));
      }
    }
    return scene;
  }
  if (name == "ramp") {
    StatusOr<Scene> scene = Scene::Create(name, rows, cols, 1);
    if (!scene.ok()) return scene;
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        const ScenePath path{range * (c + 0.5) / cols, 1.0};
        TOF_RETURN_IF_ERROR(scene->SetPaths(r, c, {&path, 1}));
      }
    }
    return scene;
  }
  if (name == "two-bounce" || name == "three-bounce") {
    const std::size_t layers = name == "two-bounce" ? 1 : 2;
    if (o.layer_depths_m.size() < layers ||
        o.amplitude_ratios.size() < layers) {
      return InvalidArgument("scene '" + name + "' needs " +
                             std::to_string(layers) +
                             " layer depths and amplitude ratios");
    }
    for (std::size_t k = 0; k < layers; ++k) {
      TOF_RETURN_IF_ERROR(
          CheckDepth("layer depth", o.layer_depths_m[k], range));
      const double ratio = o.amplitude_ratios[k];
      if (!std::isfinite(ratio) || ratio <= 0.0 || ratio > 1.0) {
        return InvalidArgument("amplitude ratio " + std::to_string(ratio) +
                               " outside (0, 1]");
      }
    }
    TOF_RETURN_IF_ERROR(
        CheckDepth("background min", o.background_min_m, range));
    TOF_RETURN_IF_ERROR(
        CheckDepth("background max", o.background_max_m, range));
    StatusOr<Scene> scene =
        Scene::Create(name, rows, cols, static_cast<int>(layers) + 1);
    if (!scene.ok()) return scene;
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        std::vector<ScenePath> paths;
        if (layers == 1) {
          const bool inside = kTwoBounceRects[0].Contains(r, c, rows, cols) ||
                              kTwoBounceRects[1].Contains(r, c, rows, cols);
          const double bg = Background(o, (c + 0.5) / cols);
          if (inside) {
            paths = {{o.layer_depths_m[0], 1.0}, {bg, o.amplitude_ratios[0]}};
          } else {
            paths = {{bg, 1.0}};
          }
        } else {
          const Rect& rect = kThreeBounceRect;
          if (rect.Contains(r, c, rows, cols)) {
            // The background sweeps min..max across the rectangle.
            const double x =
                ((c + 0.5) / cols - rect.left) / (rect.right - rect.left);
            paths = {{o.layer_depths_m[0], 1.0},
                     {o.layer_depths_m[1], o.amplitude_ratios[0]},
                     {Background(o, x), o.amplitude_ratios[1]}};
          } else {
            paths = {{Background(o, (c + 0.5) / cols), 1.0}};
          }
        }
        TOF_RETURN_IF_ERROR(scene->SetPaths(r, c, paths));
      }
    }
    return scene;
  }
  // corner
  TOF_RETURN_IF_ERROR(CheckDepth("corner depth", o.corner_depth_m, range));
  if (!(o.corner_depth_m > 0.0)) {
    return InvalidArgument("corner depth must be positive");
  }
  if (!(o.corner_albedo >= 0.0 && o.corner_albedo <= 1.0)) {
    return InvalidArgument("corner albedo " + std::to_string(o.corner_albedo) +
                           " outside [0, 1]");
  }
  if (!(o.corner_fov_deg > 0.0 && o.corner_fov_deg < 170.0)) {
    return InvalidArgument("corner field of view " +
                           std::to_string(o.corner_fov_deg) +
                           " deg outside (0, 170)");
  }
  StatusOr<Scene> scene = Scene::Create(name, rows, cols, 1);
  if (!scene.ok()) return scene;
  TOF_RETURN_IF_ERROR(MakeCorner(o, &*scene));
  return scene;
}

StatusOr<Scene> MakeTransientScene(std::string name,
                                   int rows,
                                   int cols,
                                   int bins,
                                   std::vector<float> values,
                                   double bin_width_s,
                                   double start_delay_s,
                                   double scale) {
  if (!std::isfinite(scale) || scale <= 0.0) {
    return InvalidArgument("transient scale " + std::to_string(scale) +
                           " must be positive");
  }
  StatusOr<Scene> scene = Scene::Create(std::move(name), rows, cols, 1);
  if (!scene.ok()) return scene;
  double total = 0.0;
  for (float& v : values) {
    v = static_cast<float>(v * scale);
    if (std::isfinite(v)) total += v;
  }
  TransientProfiles t;
  t.bins = bins;
  t.bin_width_s = bin_width_s;
  t.start_delay_s = start_delay_s;
  t.values = std::move(values);
  TOF_RETURN_IF_ERROR(scene->SetTransient(std::move(t)));
  if (!(total > 0.0)) {
    return InvalidArgument("transient cube is all zeros (no light returns)");
  }
  return scene;
}

StatusOr<Scene> LoadTransientScene(const std::string& npy_path,
                                   double bin_width_s,
                                   double start_delay_s,
                                   double scale) {
  StatusOr<io::NpyArray> array = io::ReadNpy(npy_path);
  if (!array.ok()) return array.status();
  const std::string where = "transient cube '" + npy_path + "': ";
  if (array->dtype != io::NpyDtype::kFloat32 &&
      array->dtype != io::NpyDtype::kFloat64) {
    return InvalidArgument(where + "dtype " + io::NpyDtypeName(array->dtype) +
                           ", expected float32 or float64");
  }
  if (array->shape.size() != 3) {
    return InvalidArgument(where + "shape " + io::ShapeToString(array->shape) +
                           ", expected (rows, cols, bins)");
  }
  for (std::int64_t dim : array->shape) {
    if (dim < 1 || dim > 1'000'000) {
      return InvalidArgument(where + "shape " +
                             io::ShapeToString(array->shape) +
                             " has an empty or oversized dimension");
    }
  }
  std::vector<float> values;
  if (array->dtype == io::NpyDtype::kFloat32) {
    auto v = array->view<float>();
    values.assign(v.begin(), v.end());
  } else {
    auto v = array->view<double>();
    values.resize(v.size());
    std::transform(v.begin(), v.end(), values.begin(), [](double x) {
      return static_cast<float>(x);
    });
  }
  array->bytes.clear();
  array->bytes.shrink_to_fit();
  StatusOr<Scene> scene = MakeTransientScene(npy_path,
                                             static_cast<int>(array->shape[0]),
                                             static_cast<int>(array->shape[1]),
                                             static_cast<int>(array->shape[2]),
                                             std::move(values),
                                             bin_width_s,
                                             start_delay_s,
                                             scale);
  if (!scene.ok()) {
    return InvalidArgument(where + scene.status().message());
  }
  return scene;
}

}  // namespace tof::sim
