// Fuzz target server_options: the JSON config file of tof-server.
//
// Input: the file's bytes, written to a temporary file that
// `tof-server --config <file>` reads through server::ParseServerOptions
// (CLI11 with the JSON reader of options.cc, then every flag's check).
// What ParseServerOptions prints (usage errors) is discarded.

#include <iostream>
#include <sstream>
#include <string>

#include "fuzz_input.h"
#include "tof/server/options.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  static tof::fuzz::InputFile file("options", ".json");
  const std::string& path = file.Write(data, size);
  const char* argv[] = {"tof-server", "--config", path.c_str()};
  std::ostringstream discard;
  std::streambuf* out = std::cout.rdbuf(discard.rdbuf());
  std::streambuf* err = std::cerr.rdbuf(discard.rdbuf());
  const tof::server::ParsedOptions parsed =
      tof::server::ParseServerOptions(3, argv, "fuzz");
  std::cout.rdbuf(out);
  std::cerr.rdbuf(err);
  (void)parsed;
  return 0;
}
