#pragma once
// Every way a StreamConfig can be wrong, with the start of the error message
// that must name the field. Shared by the tof_wire unit tests and the
// in-process server tests (which expect INVALID_ARGUMENT with that message).

#include <cmath>
#include <functional>
#include <limits>

#include "tof/v1/reconstruction.pb.h"

namespace tof::testing {

// A valid config the cases below break one field of: 8 x 12 subpixels,
// FOUR_TAP, matrix pencil, 2 paths, default plan and tile.
inline v1::StreamConfig ValidConfig() {
  v1::StreamConfig c;
  c.mutable_sensor()->set_rows(8);
  c.mutable_sensor()->set_cols(12);
  c.mutable_sensor()->set_layout(v1::SAMPLE_LAYOUT_FOUR_TAP);
  c.set_method(v1::METHOD_MATRIX_PENCIL);
  c.set_max_paths(2);
  return c;
}

struct BadStreamConfig {
  const char* name;
  std::function<void(v1::StreamConfig*)> mutate;
  const char* message;
};

inline const BadStreamConfig kBadStreamConfigs[] = {
    {"max_paths_zero",
     [](v1::StreamConfig* c) { c->set_max_paths(0); },
     "config.max_paths: 0 is not in [1, 10]"},
    {"max_paths_too_many",
     [](v1::StreamConfig* c) { c->set_max_paths(11); },
     "config.max_paths: 11 is not in [1, 10]"},
    {"max_paths_baseline",
     [](v1::StreamConfig* c) {
       c->set_method(v1::METHOD_BASELINE);
       c->set_max_paths(2);
     },
     "config.max_paths: 2 is not in [1, 1]"},
    {"method_unspecified",
     [](v1::StreamConfig* c) { c->set_method(v1::METHOD_UNSPECIFIED); },
     "config.method: unspecified"},
    {"method_unknown",
     [](v1::StreamConfig* c) { c->set_method(static_cast<v1::Method>(42)); },
     "config.method: unknown value 42"},
    {"layout_unspecified",
     [](v1::StreamConfig* c) {
       c->mutable_sensor()->set_layout(v1::SAMPLE_LAYOUT_UNSPECIFIED);
     },
     "config.sensor.layout: unspecified"},
    {"rows_zero",
     [](v1::StreamConfig* c) { c->mutable_sensor()->set_rows(0); },
     "config.sensor.rows: 0 is not in [1, 16384]"},
    {"cols_huge",
     [](v1::StreamConfig* c) { c->mutable_sensor()->set_cols(1u << 20); },
     "config.sensor.cols: 1048576 is not in [1, 16384]"},
    {"rows_not_tile_multiple",
     [](v1::StreamConfig* c) { c->mutable_sensor()->set_rows(6); },
     "config.sensor.rows: 6 is not a multiple of the tile's 4"},
    {"cols_not_tile_multiple",
     [](v1::StreamConfig* c) { c->mutable_sensor()->set_cols(10); },
     "config.sensor.cols: 10 is not a multiple of the tile's 4"},
    {"base_frequency_negative",
     [](v1::StreamConfig* c) {
       c->mutable_frequency_plan()->set_base_frequency_hz(-4e6);
     },
     "config.frequency_plan.base_frequency_hz: -4000000 Hz is not in [1000, "
     "10000000000] Hz"},
    {"base_frequency_tiny",
     [](v1::StreamConfig* c) {
       c->mutable_frequency_plan()->set_base_frequency_hz(1e-300);
     },
     "config.frequency_plan.base_frequency_hz: 1e-300 Hz is not in [1000, "
     "10000000000] Hz"},
    {"base_frequency_huge",
     [](v1::StreamConfig* c) {
       c->mutable_frequency_plan()->set_base_frequency_hz(1e300);
     },
     "config.frequency_plan.base_frequency_hz: 1e+300 Hz is not in [1000, "
     "10000000000] Hz"},
    {"min_separation_default_beyond_the_range_for_idft",
     [](v1::StreamConfig* c) {
       c->set_method(v1::METHOD_IDFT);
       c->mutable_frequency_plan()->set_base_frequency_hz(2e8);
     },
     "config.min_separation_m: the default 1 m (0 set) is not in [0, 0.749"},
    {"base_frequency_nan",
     [](v1::StreamConfig* c) {
       c->mutable_frequency_plan()->set_base_frequency_hz(std::nan(""));
     },
     "config.frequency_plan.base_frequency_hz"},
    {"harmonic_zero",
     [](v1::StreamConfig* c) { c->mutable_frequency_plan()->add_harmonics(0); },
     "config.frequency_plan.harmonics[0]: 0 is not in [1, 65536]"},
    {"harmonics_not_increasing",
     [](v1::StreamConfig* c) {
       for (int l : {1, 3, 2}) c->mutable_frequency_plan()->add_harmonics(l);
     },
     "config.frequency_plan.harmonics[2]: 2 is not greater than the previous"},
    {"tile_absent_for_non_square_plan",
     [](v1::StreamConfig* c) {
       for (int l = 1; l <= 8; ++l)
         c->mutable_frequency_plan()->add_harmonics(l);
     },
     "config.sensor.tile: absent, and the plan's 8 harmonics"},
    {"tile_height_zero",
     [](v1::StreamConfig* c) {
       c->mutable_sensor()->mutable_tile()->set_width(4);
     },
     "config.sensor.tile.height: 0 is not in [1, 64]"},
    {"tile_entries",
     [](v1::StreamConfig* c) {
       auto* t = c->mutable_sensor()->mutable_tile();
       t->set_height(4);
       t->set_width(4);
       t->add_harmonics(1);
     },
     "config.sensor.tile.harmonics: has 1 entries, height * width = 16"},
    {"tile_does_not_cover_plan",
     [](v1::StreamConfig* c) {
       auto* t = c->mutable_sensor()->mutable_tile();
       t->set_height(4);
       t->set_width(4);
       for (int i = 0; i < 16; ++i) t->add_harmonics(1);
     },
     "config.sensor.tile: "},
    {"idft_lambda_small",
     [](v1::StreamConfig* c) { c->set_idft_lambda(0.5); },
     "config.idft_lambda: 0.5 is not in [1, 10000]"},
    {"idft_lambda_huge",
     [](v1::StreamConfig* c) { c->set_idft_lambda(1e9); },
     "config.idft_lambda: 1000000000 is not in [1, 10000]"},
    {"min_separation_negative",
     [](v1::StreamConfig* c) { c->set_min_separation_m(-1); },
     "config.min_separation_m: -1 is not in [0, 37.47"},
    {"estimate_path_count_with_idft",
     [](v1::StreamConfig* c) {
       c->set_method(v1::METHOD_IDFT);
       c->set_estimate_path_count(true);
     },
     "config.estimate_path_count: only supported by METHOD_MATRIX_PENCIL"},
    {"path_count_threshold",
     [](v1::StreamConfig* c) { c->set_path_count_threshold(1.5); },
     "config.path_count_threshold: 1.5 is not in (0, 1)"},
    {"refinement_unspecified",
     [](v1::StreamConfig* c) {
       c->add_refinements(v1::REFINEMENT_CADZOW);
       c->add_refinements(v1::REFINEMENT_UNSPECIFIED);
     },
     "config.refinements[1]: unspecified"},
    {"refinement_twice",
     [](v1::StreamConfig* c) {
       c->add_refinements(v1::REFINEMENT_CADZOW);
       c->add_refinements(v1::REFINEMENT_CADZOW);
     },
     "config.refinements[1]: cadzow is listed twice"},
    {"cadzow_iterations",
     [](v1::StreamConfig* c) { c->set_cadzow_iterations(5000); },
     "config.cadzow_iterations: 5000 is not in [1, 1000]"},
    {"polish_iterations_zero",
     [](v1::StreamConfig* c) {
       c->add_refinements(v1::REFINEMENT_POLISH);
       c->mutable_polish()->set_max_iterations(0);
     },
     "config.polish.max_iterations: 0 is not in [1, 100]"},
    {"polish_iterations_huge",
     [](v1::StreamConfig* c) {
       c->add_refinements(v1::REFINEMENT_POLISH);
       c->mutable_polish()->set_max_iterations(101);
     },
     "config.polish.max_iterations: 101 is not in [1, 100]"},
    {"polish_tolerance_negative",
     [](v1::StreamConfig* c) {
       c->add_refinements(v1::REFINEMENT_POLISH);
       c->mutable_polish()->set_depth_tolerance_m(-1e-9);
     },
     "config.polish.depth_tolerance_m: -1e-09 is not a finite tolerance >= 0 "
     "m"},
    {"polish_tolerance_infinite",
     [](v1::StreamConfig* c) {
       c->add_refinements(v1::REFINEMENT_POLISH);
       c->mutable_polish()->set_depth_tolerance_m(
           std::numeric_limits<double>::infinity());
     },
     "config.polish.depth_tolerance_m: inf is not a finite tolerance >= 0 m"},
    {"polish_tolerance_nan",
     [](v1::StreamConfig* c) {
       c->add_refinements(v1::REFINEMENT_POLISH);
       c->mutable_polish()->set_depth_tolerance_m(std::nan(""));
     },
     "config.polish.depth_tolerance_m: "},
    {"polish_tolerance_sigma_negative",
     [](v1::StreamConfig* c) {
       c->add_refinements(v1::REFINEMENT_POLISH);
       c->mutable_polish()->set_depth_tolerance_sigma(-0.5);
     },
     "config.polish.depth_tolerance_sigma: -0.5 is not a finite share of the "
     "standard error >= 0"},
    {"polish_tolerance_sigma_nan",
     [](v1::StreamConfig* c) {
       c->add_refinements(v1::REFINEMENT_POLISH);
       c->mutable_polish()->set_depth_tolerance_sigma(std::nan(""));
     },
     "config.polish.depth_tolerance_sigma: "},
    {"polish_restarts_huge",
     [](v1::StreamConfig* c) {
       c->add_refinements(v1::REFINEMENT_POLISH);
       c->mutable_polish()->set_residual_restarts(9);
     },
     "config.polish.residual_restarts: 9 is not in [0, 8]"},
    {"polish_restart_coherence_one",
     [](v1::StreamConfig* c) {
       c->add_refinements(v1::REFINEMENT_POLISH);
       c->mutable_polish()->set_restart_coherence(1.0);
     },
     "config.polish.restart_coherence: 1 is not in [0, 1)"},
    {"polish_restart_coherence_large",
     [](v1::StreamConfig* c) {
       c->add_refinements(v1::REFINEMENT_POLISH);
       c->mutable_polish()->set_restart_coherence(1.5);
     },
     "config.polish.restart_coherence: 1.5 is not in [0, 1)"},
    {"polish_restart_coherence_negative",
     [](v1::StreamConfig* c) {
       c->add_refinements(v1::REFINEMENT_POLISH);
       c->mutable_polish()->set_restart_coherence(-0.25);
     },
     "config.polish.restart_coherence: -0.25 is not in [0, 1)"},
    {"polish_restart_coherence_nan",
     [](v1::StreamConfig* c) {
       c->add_refinements(v1::REFINEMENT_POLISH);
       c->mutable_polish()->set_restart_coherence(std::nan(""));
     },
     "config.polish.restart_coherence: "},
    {"polish_settings_without_polish",
     [](v1::StreamConfig* c) {
       c->add_refinements(v1::REFINEMENT_CADZOW);
       c->mutable_polish()->set_residual_restarts(0);
     },
     "config.polish: set, but config.refinements does not include polish"},
    {"calibration_required",
     [](v1::StreamConfig* c) { c->add_refinements(v1::REFINEMENT_SC); },
     "config.calibration_id: required by refinement sc"},
    {"calibration_id_traversal",
     [](v1::StreamConfig* c) { c->set_calibration_id("../etc"); },
     "config.calibration_id: \"..?etc\" is not a valid calibration id"},
    {"calibration_version_without_id",
     [](v1::StreamConfig* c) { c->set_calibration_version(3); },
     "config.calibration_version: 3 given without a calibration_id"},
    {"matrix_pencil_non_uniform_plan",
     [](v1::StreamConfig* c) {
       for (int l : {1, 2, 4, 8}) c->mutable_frequency_plan()->add_harmonics(l);
     },
     "config.method: matrix-pencil cannot run on this frequency plan"},
};

}  // namespace tof::testing
