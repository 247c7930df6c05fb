#pragma once
// A result table of the accuracy harness: named columns, rows of formatted
// cells. Written as CSV (machine-readable, read by scripts/plot_accuracy.py)
// and as a GitHub-flavoured markdown table (docs/accuracy.md).

#include <string>
#include <vector>

#include "tof/status.h"

namespace tof::accuracy {

struct Table {
  std::string name;   // file stem, e.g. "table1_frequencies"
  std::string title;  // one line shown above the markdown table
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;

  // Appends a row; it must have columns.size() cells (asserted).
  void AddRow(std::vector<std::string> cells);
  std::string ToCsv() const;
  std::string ToMarkdown() const;
};

// Fixed-point formatting with `decimals` digits; NaN and Inf print as "-".
std::string Fmt(double value, int decimals = 2);
// "1/16" style for amplitude ratios 1/k (k integer), else Fmt(value, 3).
std::string FmtRatio(double value);

// Writes `text` to `path` (created or truncated). Errors name the path.
Status WriteTextFile(const std::string& path, const std::string& text);

}  // namespace tof::accuracy
