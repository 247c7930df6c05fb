#pragma once
// The tof-client subcommands. Each registers itself on `app`; its callback
// stores the process exit code in *exit_code.

#include <CLI/CLI.hpp>

#include "cli_common.h"

namespace tof::client::cli {

void AddHealthCommand(CLI::App* app,
                      ConnectionFlags* connection,
                      int* exit_code);
void AddCalibCommand(CLI::App* app,
                     ConnectionFlags* connection,
                     int* exit_code);
void AddStreamCommand(CLI::App* app,
                      ConnectionFlags* connection,
                      int* exit_code);
void AddRecordCommand(CLI::App* app, int* exit_code);
void AddReplayCommand(CLI::App* app,
                      ConnectionFlags* connection,
                      int* exit_code);

}  // namespace tof::client::cli
