#include "sim_flags.h"

namespace tof::client::cli {

void AddSimulationFlags(CLI::App* app, SimulationOptions* o) {
  app->add_option("--scene",
                  o->scene,
                  "Built-in scene: plane, ramp, two-bounce, three-bounce, "
                  "corner")
      ->capture_default_str();
  app->add_option(
         "--rows", o->rows, "Sensor subpixel rows (multiple of the 4x4 tile)")
      ->capture_default_str();
  app->add_option("--cols", o->cols, "Sensor subpixel columns")
      ->capture_default_str();
  app->add_option("--correlation",
                  o->correlation,
                  "Instrument response: ideal, finite-pulse, distorted, "
                  "realistic (distorted + driver low-pass and skew)")
      ->capture_default_str();
  app->add_option("--pulse-width-s", o->pulse_width_s, "Light pulse width, s")
      ->capture_default_str();
  app->add_option("--noise",
                  o->noise,
                  "Noise model: sensor (shot, read, ambient, FPN, ADC) or "
                  "ideal")
      ->capture_default_str();
  app->add_option("--snr-db",
                  o->snr_db,
                  "White Gaussian noise at this SNR per coefficient (dB) "
                  "instead of --noise");
  app->add_option("--seed", o->seed, "Temporal noise seed")
      ->capture_default_str();
  app->add_option(
         "--layout", o->layout, "Raw sample layout: four-tap or differential")
      ->capture_default_str();
  app->add_option("--sample-type",
                  o->sample_type,
                  "Samples on the wire: float32; uint16 (the 12-bit ADC "
                  "codes as read out: half the bytes; four-tap, --noise "
                  "sensor); or int16 (the signed codes of the differential "
                  "readout: half again; differential, --noise sensor)")
      ->capture_default_str();
  app->add_option("--sensor-id", o->sensor_id, "Sensor id sent to the server")
      ->capture_default_str();
}

void AddReconstructionFlags(CLI::App* app, ReconstructionOptions* o) {
  app->add_option(
         "--method", o->method, "Depth method: baseline, idft, matrix-pencil")
      ->capture_default_str();
  app->add_option("--max-paths", o->max_paths, "Paths per pixel, >= 1")
      ->capture_default_str();
  app->add_option(
      "--refine",
      o->refine,
      "Refinements in order, comma separated: irf, sc, pdf-sc, "
      "cadzow, polish (polish last: it refits the estimated paths)");
  app->add_option("--calibration-id",
                  o->calibration_id,
                  "Server calibration used by irf, sc, pdf-sc");
  app->add_option("--calibration-version",
                  o->calibration_version,
                  "Calibration version (0 = latest)")
      ->capture_default_str();
  app->add_flag("--estimate-path-count,!--fixed-path-count",
                o->estimate_path_count,
                "Matrix pencil: estimate the path count per pixel (default) "
                "or always return --max-paths paths");
  app->add_option("--path-count-threshold",
                  o->path_count_threshold,
                  "Singular-value ratio for the path count (0 = default)");
  app->add_option("--idft-lambda",
                  o->idft_lambda,
                  "IDFT super-resolution factor (0 = 1000)");
  app->add_option("--min-separation-m",
                  o->min_separation_m,
                  "IDFT minimum peak separation, m (0 = 1 m)");
  app->add_option("--cadzow-iterations",
                  o->cadzow_iterations,
                  "Cadzow iterations (0 = 15)");
  app->add_option("--polish-iterations",
                  o->polish_iterations,
                  "Polish: Levenberg-Marquardt iterations per descent, in "
                  "[1, 100] (default 6)");
  app->add_option("--polish-tolerance-m",
                  o->polish_tolerance_m,
                  "Polish: stop a descent when every depth moves less than "
                  "this, m, >= 0 (default 1e-7)");
  app->add_option("--polish-tolerance-sigma",
                  o->polish_tolerance_sigma,
                  "Polish: also stop when every step is below this share of "
                  "its depth's standard error, estimated from the residual, "
                  ">= 0; 0 = off (default 0.01)");
  app->add_option("--polish-restarts",
                  o->polish_restarts,
                  "Polish: residual restart rounds, in [0, 8]; each can "
                  "recover a misplaced weak path and costs time; 0 = plain "
                  "local descent (default 1)");
  app->add_option("--polish-restart-coherence",
                  o->polish_restart_coherence,
                  "Polish: a restart round runs only when the residual's "
                  "strongest peak explains more than this share of its "
                  "energy, in [0, 1); 0 = every round runs (default 0.5)");
  app->add_option("--max-in-flight",
                  o->max_in_flight,
                  "Frames the server may process at once for this stream "
                  "(0 = server default)");
}

void AddSweepOptions(CLI::App* app, SweepRequestOptions* o) {
  app->add_option("--id", o->id, "Calibration id to build")->required();
  app->add_option("--calib-sensor-id",
                  o->sensor_id,
                  "sensor_id stored with the calibration (default: "
                  "--sensor-id)");
  app->add_option(
         "--kind", o->kind, "Compensation: sc (eq. 19), pdf-sc (eq. 21), both")
      ->capture_default_str();
  app->add_flag("!--no-irf",
                o->irf_gains,
                "Do not send IRF gains measured from the sweep");
  app->add_option(
         "--sweep-dir",
         o->sweep_dir,
         "Load sweep_delays_s.npy, sweep_measured.npy [, sweep_depth_pdf.npy] "
         "(tof-sim sweep output) from this directory instead of "
         "simulating the sweep")
      ->check(CLI::ExistingDirectory);
  app->add_option("--steps", o->steps, "Sweep delays over one period")
      ->capture_default_str();
  app->add_option(
         "--frames-per-step", o->frames_per_step, "Frames averaged per delay")
      ->capture_default_str();
  app->add_option("--meta",
                  o->metadata,
                  "Metadata key=value pairs stored with the calibration")
      ->delimiter(',');
  AddSimulationFlags(app, &o->simulation);
}

}  // namespace tof::client::cli
