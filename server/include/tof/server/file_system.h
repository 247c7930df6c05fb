#pragma once
// The system calls the directory calibration store makes its writes durable
// with, behind one seam: tests record their order (write -> fsync -> link ->
// fsync of the directory) or make one of them fail. Every method is the
// POSIX call of its name (-1 and errno on failure); `path` names the file an
// fd-based call acts on, for records and messages.

#include <sys/types.h>

#include <string>

namespace tof::server {

class FileSystem {
 public:
  virtual ~FileSystem() = default;
  virtual int Open(const std::string& path, int flags, mode_t mode);
  virtual ssize_t Write(int fd,
                        const std::string& path,
                        const char* data,
                        std::size_t size);
  virtual int Fsync(int fd, const std::string& path);
  virtual int Link(const std::string& from, const std::string& to);
  virtual int Unlink(const std::string& path);
  virtual int Mkdir(const std::string& path, mode_t mode);

  // The real calls.
  static FileSystem& System();
};

}  // namespace tof::server
