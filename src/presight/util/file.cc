#include "presight/util/file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace presight {

Status WriteFileAtomically(const std::string& path, std::string_view text) {
  auto io_error = [&](const std::string& what, int error_number) {
    return Error(ErrorCode::kIo, "cannot write '" + path + "': " + what + ": " + std::strerror(error_number));
  };
  std::string temp = path + ".tmp-XXXXXX";
  const int fd = ::mkstemp(temp.data());
  if (fd < 0) return io_error("cannot create a temporary file beside it", errno);
  auto fail = [&](const std::string& what) {
    const int error_number = errno;
    ::close(fd);
    ::unlink(temp.c_str());
    return io_error(what, error_number);
  };
  // Keep the mode of the file replaced; a new file gets rw-r--r--.
  struct stat existing {};
  const mode_t mode = ::stat(path.c_str(), &existing) == 0 ? (existing.st_mode & 07777) : 0644;
  if (::fchmod(fd, mode) != 0) return fail("cannot set the temporary file's mode");
  std::size_t written = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      return fail("writing the temporary file failed");
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) return fail("flushing the temporary file failed");
  if (::close(fd) != 0) {
    const int error_number = errno;
    ::unlink(temp.c_str());
    return io_error("closing the temporary file failed", error_number);
  }
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    const int error_number = errno;
    ::unlink(temp.c_str());
    return io_error("replacing it failed", error_number);
  }
  // Make the rename itself durable; a failure here leaves the new contents in place.
  const std::size_t slash = path.find_last_of('/');
  const std::string folder = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  if (const int dir = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY); dir >= 0) {
    (void)::fsync(dir);
    ::close(dir);
  }
  return OkStatus();
}

Result<std::string> ReadFileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int error_number = errno;
    return Error(error_number == ENOENT ? ErrorCode::kNotFound : ErrorCode::kIo,
                 "cannot read '" + path + "': " + std::strerror(error_number));
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Error(ErrorCode::kIo, "cannot read '" + path + "': read error");
  return text.str();
}

}  // namespace presight
