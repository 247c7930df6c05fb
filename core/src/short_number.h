#pragma once
// Numbers in error messages (internal, not part of the public API).

#include <cstdio>
#include <string>

namespace tof::internal {

// Three significant digits, e.g. 1e+300, 4.2e-09 or 3e+38, where
// std::to_string prints 301 digits or 0.000000.
inline std::string ShortNumber(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", v);
  return text;
}

}  // namespace tof::internal
