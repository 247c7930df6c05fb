// Fuzz target server_options: the JSON config file of tof-server.
//
// Input: the file's bytes, written to a temporary file that
// `tof-server --config <file>` reads through server::ParseServerOptions
// (CLI11 with the JSON reader of options.cc, then every flag's check).
// What ParseServerOptions prints (usage errors) is discarded.

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "tof/server/options.h"

namespace {

// One temporary file per process, rewritten for every input; removed at
// exit.
class ConfigFile final {
 public:
  ConfigFile() {
    char path[] = "/tmp/tof-fuzz-options-XXXXXX.json";
    const int fd = mkstemps(path, 5);
    if (fd < 0) {
      std::perror("mkstemps");
      std::abort();
    }
    close(fd);
    path_ = path;
  }
  ~ConfigFile() { std::remove(path_.c_str()); }
  const std::string& Write(const std::uint8_t* data, std::size_t size) {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data),
              static_cast<std::streamsize>(size));
    return path_;
  }

 private:
  std::string path_;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  static ConfigFile file;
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
