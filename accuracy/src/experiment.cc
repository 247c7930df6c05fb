#include "tof/accuracy/experiment.h"

namespace tof::accuracy {

std::string ResultMarkdown(const ExperimentResult& result,
                           const std::string& command) {
  std::string md = "## " + result.heading + "\n\n";
  if (!command.empty()) md += "Command: `" + command + "`\n\n";
  if (!result.intro.empty()) md += result.intro + "\n\n";
  for (const Table& table : result.tables) {
    md += table.ToMarkdown() + "\n";
    md += "CSV: `" + table.name + ".csv`\n\n";
  }
  if (!result.findings.empty()) md += result.findings + "\n\n";
  return md;
}

Status WriteResult(const ExperimentResult& result,
                   const std::string& directory,
                   const std::string& command) {
  for (const Table& table : result.tables) {
    TOF_RETURN_IF_ERROR(
        WriteTextFile(directory + "/" + table.name + ".csv", table.ToCsv()));
  }
  return WriteTextFile(directory + "/" + result.name + ".md",
                       ResultMarkdown(result, command));
}

}  // namespace tof::accuracy
