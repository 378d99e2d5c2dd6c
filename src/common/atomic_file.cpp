#include "common/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>

#include "common/error.h"

namespace geoflow {

void write_all(int fd, const void* data, std::size_t size, const std::string& name) {
  const char* p = static_cast<const char*>(data);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, p + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw Error("cannot write " + name + ": " + std::strerror(n < 0 ? errno : EIO));
    done += static_cast<std::size_t>(n);
  }
}

void write_file_atomically(const std::string& path,
                           const std::function<void(int fd, const std::string& tmp)>& write) {
  if (path.empty()) throw Error("cannot write a file with an empty name");
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw Error("cannot write " + path + " (opening " + tmp + "): " + std::strerror(errno));
  }
  try {
    write(fd, tmp);
    if (::fsync(fd) != 0) throw Error("cannot flush " + tmp + " to disk: " + std::strerror(errno));
  } catch (const std::exception& e) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw Error(std::string(e.what()) + " (writing " + path + "; it is left as it was)");
  }
  if (::close(fd) != 0) {
    const std::string reason = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw Error("cannot write " + tmp + ": " + reason + " (writing " + path + "; it is left as it was)");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw Error("cannot rename " + tmp + " to " + path + ": " + reason);
  }
}

void write_file_atomically(const std::string& path, const std::string& bytes) {
  write_file_atomically(path, [&bytes](int fd, const std::string& tmp) { write_all(fd, bytes.data(), bytes.size(), tmp); });
}

}  // namespace geoflow
