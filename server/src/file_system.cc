#include "tof/server/file_system.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace tof::server {

int FileSystem::Open(const std::string& path, int flags, mode_t mode) {
  return ::open(path.c_str(), flags, mode);
}

ssize_t FileSystem::Write(int fd,
                          const std::string& /*path*/,
                          const char* data,
                          std::size_t size) {
  return ::write(fd, data, size);
}

int FileSystem::Fsync(int fd, const std::string& /*path*/) {
  return ::fsync(fd);
}

int FileSystem::Link(const std::string& from, const std::string& to) {
  return ::link(from.c_str(), to.c_str());
}

int FileSystem::Unlink(const std::string& path) {
  return ::unlink(path.c_str());
}

int FileSystem::Mkdir(const std::string& path, mode_t mode) {
  return ::mkdir(path.c_str(), mode);
}

FileSystem& FileSystem::System() {
  static FileSystem system;
  return system;
}

}  // namespace tof::server
