#pragma once
// Minimal strict CSV reading for the simulator's input tables: comma
// separated numbers, '#' comments, blank lines skipped, fields trimmed.

#include <string>
#include <vector>

#include "tof/status.h"

namespace tof::sim::internal {

struct CsvLine {
  int line_number = 0;  // 1-based, in the file
  std::vector<std::string> fields;
};

// Reads every non-blank, non-comment line. Errors name the path.
StatusOr<std::vector<CsvLine>> ReadCsvLines(const std::string& path);

// True when the whole field parses as a finite or infinite double.
bool ParseDouble(const std::string& field, double* value);
bool ParseInt(const std::string& field, int* value);

}  // namespace tof::sim::internal
