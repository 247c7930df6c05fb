#pragma once
// Pieces every fuzz target shares: reporting a broken contract, and handing
// an input to code that reads a file.

#include <cstddef>
#include <cstdint>
#include <string>

namespace tof::fuzz {

// A contract the code under test broke for this input: prints
// "<target>: <what>" and aborts, which libFuzzer reports as a crash and
// keeps the input of.
[[noreturn]] void FuzzFailure(const char* target, const std::string& what);

// One temporary file per process, /tmp/tof-fuzz-<name>-XXXXXX<suffix>,
// rewritten with every input and removed at exit.
class InputFile final {
 public:
  InputFile(const std::string& name, const std::string& suffix);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  // Replaces the file's bytes with the input's; returns its path.
  const std::string& Write(const std::uint8_t* data, std::size_t size);

 private:
  std::string path_;
};

}  // namespace tof::fuzz
