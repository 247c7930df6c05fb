#pragma once
// Process-wide logging setup (spdlog default logger, stderr).
// text: "2026-12-13T08:00:00.123Z info  message"
// json: {"time":"2026-12-13T08:00:00.123Z","level":"info","thread":123,
//        "msg":"..."} one object per line, message JSON-escaped.

#include <string>

#include "tof/status.h"

namespace tof::server {

// level: trace|debug|info|warn|error; format: text|json.
Status SetupLogging(const std::string& level, const std::string& format);

}  // namespace tof::server
