// tof-client: command-line client of the iToF reconstruction service.
//   stream   simulate a scene, stream it, save depth maps, print RMSE
//   record   simulate a scene into a recording file
//   replay   stream a recording
//   calib    put | get | list | delete | build calibrations
//   health   grpc.health.v1 check (exit 0 only when SERVING)

#include <CLI/CLI.hpp>

#include "cli_common.h"
#include "commands.h"
#include "tof/wire/resident_message_buffers.h"

int main(int argc, char** argv) {
  tof::wire::KeepMessageBuffersResident();
  using namespace tof::client::cli;
  CLI::App app{
      "tof-client: stream simulated or recorded iToF frames to a tof-server, "
      "manage its calibrations, check its health"};
  app.require_subcommand(1);
  app.fallthrough();
  ConnectionFlags connection;
  AddConnectionFlags(&app, &connection);
  int exit_code = kExitOk;
  AddStreamCommand(&app, &connection, &exit_code);
  AddRecordCommand(&app, &exit_code);
  AddReplayCommand(&app, &connection, &exit_code);
  AddCalibCommand(&app, &connection, &exit_code);
  AddHealthCommand(&app, &connection, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  }
  return exit_code;
}
