#pragma once
// Built-in scenes with ground truth, and scenes from transient cubes.
//
//   plane        one fronto-parallel path at plane_depth_m, amplitude 1.
//   ramp         one path; depth rises linearly along the columns over the
//                whole unambiguous range: d(c) = range * (c + 0.5) / cols
//                (0.15 m .. 37.3 m for 128 columns at 4 MHz), amplitude 1.
//   two-bounce   background (one path, depth background_min_m on the left
//                to background_max_m on the right) plus, over two
//                rectangles, a layer at layer_depths_m[0] (1 m): inside, the
//                layer has amplitude 1 and the background
//                amplitude_ratios[0] (1/4), as in Fig. 11.
//   three-bounce background plus, over one rectangle, layers at
//                layer_depths_m[0..1] (1 m, 4 m): inside, amplitudes
//                1, ratios[0], ratios[1] (1, 1/4, 1/16) for the 1 m layer,
//                the 4 m layer and the background; inside the rectangle the
//                background sweeps background_min_m..max_m (5..15 m) across
//                the rectangle's columns, as the third bounce of Fig. 14.
//   corner       a room corner: two vertical Lambertian walls at +-45 degrees
//                meeting corner_depth_m straight ahead; direct path per pixel
//                (radial distance, amplitude ~ albedo cos(theta) / r^2,
//                normalised to 1 at the corner) plus diffuse one-bounce
//                inter-reflections between the walls as a transient profile
//                (radiosity between wall patches: form factor
//                cos cos A / (pi r^2 + A) times albedo; bins of 50 ps). See
//                builtin_scenes.cc for the geometry.
//
// Rectangles are placed at fixed fractions of the image so any size works.

#include <string>
#include <vector>

#include "tof/sim/scene.h"
#include "tof/status.h"

namespace tof::sim {

struct SceneOptions {
  int macro_rows = 32;  // 128 / 4
  int macro_cols = 32;
  double base_frequency_hz = 4.0e6;  // sets the ramp's range
  double plane_depth_m = 7.5;
  double background_min_m = 5.0;
  double background_max_m = 15.0;
  std::vector<double> layer_depths_m = {1.0, 4.0};
  std::vector<double> amplitude_ratios = {0.25, 0.0625};
  double corner_depth_m = 4.0;
  double corner_albedo = 0.7;
  double corner_fov_deg = 60.0;  // horizontal field of view
};

// "plane", "ramp", "two-bounce", "three-bounce", "corner".
const std::vector<std::string>& BuiltinSceneNames();

// Builds a built-in scene. Errors (INVALID_ARGUMENT): unknown name (the
// message lists the known ones), sizes < 1, depths outside
// [0, unambiguous range), ratios not in (0, 1], too few layer depths or
// ratios for the scene, albedo outside [0, 1], fov outside (0, 170).
StatusOr<Scene> MakeBuiltinScene(const std::string& name,
                                 const SceneOptions& options);

// A diffuse scene from a transient cube: `values` is rows x cols x bins
// (C order), one profile per macro-pixel, bins of bin_width_s starting at
// start_delay_s. `scale` multiplies every bin (to set the photometry).
// Ground-truth paths are left empty; first-return and dominant depths come
// from the profiles. Errors: wrong sizes, non-finite or negative values
// (first offender named), bin width not positive, all bins zero.
StatusOr<Scene> MakeTransientScene(std::string name,
                                   int rows,
                                   int cols,
                                   int bins,
                                   std::vector<float> values,
                                   double bin_width_s,
                                   double start_delay_s = 0.0,
                                   double scale = 1.0);

// Loads a transient cube from .npy: float32 or float64, shape
// (rows, cols, bins) (the iToF2dToF renders are 240 x 320 x 2000 with
// 33.33 ps bins). Errors name the file and the problem: unreadable, wrong
// dtype ("dtype complex128, expected float32 or float64"), wrong rank
// ("shape (240, 320), expected (rows, cols, bins)"), plus MakeTransientScene's.
StatusOr<Scene> LoadTransientScene(const std::string& npy_path,
                                   double bin_width_s,
                                   double start_delay_s = 0.0,
                                   double scale = 1.0);

}  // namespace tof::sim
