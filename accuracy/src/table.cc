#include "tof/accuracy/table.h"

#include <cassert>
#include <cmath>
#include <cstdio>
#include <fstream>

namespace tof::accuracy {
namespace {

std::string CsvEscape(const std::string& cell) {
  if (cell.find_first_of(",\"\n") == std::string::npos) return cell;
  std::string out = "\"";
  for (char c : cell) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace

void Table::AddRow(std::vector<std::string> cells) {
  assert(cells.size() == columns.size());
  rows.push_back(std::move(cells));
}

std::string Table::ToCsv() const {
  std::string out;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i) out += ',';
    out += CsvEscape(columns[i]);
  }
  out += '\n';
  for (const auto& row : rows) {
    for (std::size_t i = 0; i < row.size(); ++i) {
      // Missing values are empty in CSV (NaN for numpy), "-" in markdown.
      if (i) out += ',';
      if (row[i] != "-") out += CsvEscape(row[i]);
    }
    out += '\n';
  }
  return out;
}

std::string Table::ToMarkdown() const {
  std::string out;
  if (!title.empty()) {
    out += "**";
    out += title;
    out += "**\n\n";
  }
  out += "|";
  for (const auto& c : columns) {
    out += ' ';
    out += c;
    out += " |";
  }
  out += "\n|";
  for (std::size_t i = 0; i < columns.size(); ++i)
    out += i == 0 ? " --- |" : " ---: |";
  out += "\n";
  for (const auto& row : rows) {
    out += "|";
    for (const auto& cell : row) {
      out += ' ';
      out += cell;
      out += " |";
    }
    out += "\n";
  }
  return out;
}

std::string Fmt(double value, int decimals) {
  if (!std::isfinite(value)) return "-";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  return buffer;
}

std::string FmtRatio(double value) {
  if (value > 0 && value <= 1) {
    const double inverse = 1.0 / value;
    if (std::abs(inverse - std::round(inverse)) < 1e-9) {
      return inverse == 1.0 ? "1" : "1/" + std::to_string(std::lround(inverse));
    }
  }
  return Fmt(value, 3);
}

Status WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) return InvalidArgument("cannot open '" + path + "' for writing");
  file << text;
  file.close();
  if (!file) return Internal("writing '" + path + "' failed");
  return Status::Ok();
}

}  // namespace tof::accuracy
