#include "csv.h"

#include <cerrno>
#include <cstdlib>
#include <fstream>

namespace tof::sim::internal {
namespace {

std::string Trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t\r\n");
  if (begin == std::string::npos) return "";
  const auto end = s.find_last_not_of(" \t\r\n");
  return s.substr(begin, end - begin + 1);
}

}  // namespace

StatusOr<std::vector<CsvLine>> ReadCsvLines(const std::string& path) {
  std::ifstream in(path);
  if (!in) return InvalidArgument("cannot open CSV file '" + path + "'");
  std::vector<CsvLine> lines;
  std::string text;
  int number = 0;
  while (std::getline(in, text)) {
    ++number;
    const std::string trimmed = Trim(text);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    CsvLine line;
    line.line_number = number;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = trimmed.find(',', start);
      line.fields.push_back(Trim(trimmed.substr(
          start,
          comma == std::string::npos ? std::string::npos : comma - start)));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    lines.push_back(std::move(line));
  }
  if (in.bad()) return InvalidArgument("cannot read CSV file '" + path + "'");
  return lines;
}

bool ParseDouble(const std::string& field, double* value) {
  if (field.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(field.c_str(), &end);
  if (end != field.c_str() + field.size() || errno == ERANGE) return false;
  *value = v;
  return true;
}

bool ParseInt(const std::string& field, int* value) {
  if (field.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(field.c_str(), &end, 10);
  if (end != field.c_str() + field.size() || errno == ERANGE ||
      v < -1'000'000'000L || v > 1'000'000'000L) {
    return false;
  }
  *value = static_cast<int>(v);
  return true;
}

}  // namespace tof::sim::internal
