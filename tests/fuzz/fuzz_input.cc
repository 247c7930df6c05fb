#include "fuzz_input.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <vector>

namespace tof::fuzz {

void FuzzFailure(const char* target, const std::string& what) {
  std::fprintf(stderr, "%s: %s\n", target, what.c_str());
  std::abort();
}

InputFile::InputFile(const std::string& name, const std::string& suffix) {
  const std::string pattern = "/tmp/tof-fuzz-" + name + "-XXXXXX" + suffix;
  std::vector<char> path(pattern.begin(), pattern.end());
  path.push_back('\0');
  const int fd = mkstemps(path.data(), static_cast<int>(suffix.size()));
  if (fd < 0) {
    std::perror("mkstemps");
    std::abort();
  }
  close(fd);
  path_ = path.data();
}

InputFile::~InputFile() { std::remove(path_.c_str()); }

const std::string& InputFile::Write(const std::uint8_t* data,
                                    std::size_t size) {
  std::ofstream out(path_, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data),
            static_cast<std::streamsize>(size));
  return path_;
}

}  // namespace tof::fuzz
