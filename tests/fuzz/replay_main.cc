// The main() of a fuzz target built without libFuzzer (TOF_FUZZ off): runs
// LLVMFuzzerTestOneInput once over every file given, or every regular file
// directly inside a directory given (sorted by name, dotfiles skipped), so
// the ordinary ctest replays the regression and seed inputs.
//
// Usage: fuzz_<target> [--help] PATH...
// Exit status: 0 when every input ran (a finding aborts the process with the
// sanitizer's or the target's report), 2 on a usage error or a path that
// does not exist or cannot be read.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size);

namespace {

constexpr int kExitUsage = 2;

bool ReadFile(const std::filesystem::path& path, std::vector<char>* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  out->assign(std::istreambuf_iterator<char>(in),
              std::istreambuf_iterator<char>());
  return !in.bad();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 ||
      std::strcmp(argv[1], "-h") == 0) {
    std::printf(
        "Usage: %s [--help] PATH...\n"
        "Runs this fuzz target's code once over each input file (a directory:\n"
        "each regular file in it, dotfiles skipped), without libFuzzer.\n",
        argv[0]);
    return argc < 2 ? kExitUsage : 0;
  }
  std::vector<std::filesystem::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::filesystem::path path(argv[i]);
    std::error_code error;
    if (std::filesystem::is_directory(path, error)) {
      std::vector<std::filesystem::path> files;
      for (const auto& entry : std::filesystem::directory_iterator(path)) {
        if (entry.is_regular_file() &&
            entry.path().filename().string().front() != '.') {
          files.push_back(entry.path());
        }
      }
      std::sort(files.begin(), files.end());
      inputs.insert(inputs.end(), files.begin(), files.end());
    } else if (std::filesystem::is_regular_file(path, error)) {
      inputs.push_back(path);
    } else {
      std::fprintf(
          stderr, "%s: %s: no such file or directory\n", argv[0], argv[i]);
      return kExitUsage;
    }
  }
  std::vector<char> bytes;
  for (const auto& input : inputs) {
    if (!ReadFile(input, &bytes)) {
      std::fprintf(stderr, "%s: %s: cannot read\n", argv[0], input.c_str());
      return kExitUsage;
    }
    std::fprintf(
        stderr, "replay %s (%zu bytes)\n", input.c_str(), bytes.size());
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()),
                           bytes.size());
  }
  std::printf("%s: replayed %zu inputs\n", argv[0], inputs.size());
  return 0;
}
