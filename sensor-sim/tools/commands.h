#pragma once
// The tof-sim subcommands. Each registers itself on `app`; its callback
// stores the process exit code in *exit_code.

#include <CLI/CLI.hpp>

namespace tof::sim::cli {

void AddRenderCommand(CLI::App* app, int* exit_code);
void AddSweepCommand(CLI::App* app, int* exit_code);

}  // namespace tof::sim::cli
