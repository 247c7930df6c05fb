#pragma once
// Protobuf messages (calibrations, sweeps) in files: JSON (protobuf's
// canonical JSON mapping, bytes as base64) when the path ends in ".json",
// binary wire format otherwise.

#include <google/protobuf/message.h>

#include <string>

#include "tof/status.h"

namespace tof::client {

// True when `path` ends in ".json" (case-sensitive).
bool IsJsonPath(const std::string& path);

// Parses `path` into `message` (cleared first). Errors name the file and,
// for JSON, the parser's complaint.
Status ReadMessageFile(const std::string& path,
                       google::protobuf::Message* message);

// Writes `message` to `path` (created or truncated); JSON is indented.
Status WriteMessageFile(const std::string& path,
                        const google::protobuf::Message& message);

// Indented JSON of `message` for printing.
std::string MessageToJson(const google::protobuf::Message& message);

}  // namespace tof::client
