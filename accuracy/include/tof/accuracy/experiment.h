#pragma once
// What every accuracy experiment returns: tables (CSV + markdown) and a
// markdown fragment for docs/accuracy.md.

#include <cstdint>
#include <string>
#include <vector>

#include "tof/accuracy/table.h"
#include "tof/status.h"

namespace tof::accuracy {

struct ExperimentResult {
  std::string name;     // experiment name, e.g. "frequencies"
  std::string heading;  // section heading in docs/accuracy.md
  std::string intro;    // markdown: what was run and how to read it
  std::vector<Table> tables;
  std::string findings;  // markdown after the tables: what the numbers say
};

// Writes <dir>/<table.name>.csv for every table and <dir>/<name>.md (the
// fragment: heading, `command`, intro, tables, findings). The directory
// must exist. Errors name the file.
Status WriteResult(const ExperimentResult& result,
                   const std::string& directory,
                   const std::string& command);

// Markdown of the fragment alone.
std::string ResultMarkdown(const ExperimentResult& result,
                           const std::string& command);

}  // namespace tof::accuracy
