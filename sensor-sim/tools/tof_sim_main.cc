// tof-sim: command-line front end of the simulated single-shot multifrequency
// iToF sensor.
//   render   raw frames of a scene with their ground truth and previews
//   sweep    a simulated calibration sweep (delays + measured phasors)
// Run `tof-sim --help`, `tof-sim render --help`, `tof-sim sweep --help` for
// every option and its default.

#include <CLI/CLI.hpp>

#include "cli_common.h"
#include "commands.h"

int main(int argc, char** argv) {
  using namespace tof::sim::cli;
  CLI::App app{
      "tof-sim: simulated single-shot multifrequency iToF sensor. 'render' "
      "makes raw frames (.npy float32 [frames][rows][cols][taps]) with ground "
      "truth per path (.npy), PNG previews and sim.json; 'sweep' makes a "
      "calibration sweep (delays + measured phasors) for self-compensation."};
  app.require_subcommand(1);
  int exit_code = kExitOk;
  AddRenderCommand(&app, &exit_code);
  AddSweepCommand(&app, &exit_code);
  CLI11_PARSE(app, argc, argv);
  return exit_code;
}
