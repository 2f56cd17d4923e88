// SPDX-License-Identifier: MIT
#include "hapticon/core/util/input_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace hapticon::core {

namespace {

std::string sizeText(std::uintmax_t bytes) {
  if (bytes >= (1u << 20)) return std::to_string(bytes >> 20) + " MiB";
  if (bytes >= (1u << 10)) return std::to_string(bytes >> 10) + " KiB";
  return std::to_string(bytes) + " bytes";
}

const char* fileTypeName(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a named pipe";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "a device";
  return "not a regular file";
}

// An open descriptor, closed on every path out.
class Descriptor {
 public:
  explicit Descriptor(int fd) : fd_(fd) {}
  ~Descriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  Descriptor(const Descriptor&) = delete;
  Descriptor& operator=(const Descriptor&) = delete;
  int get() const { return fd_; }
  int release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }

 private:
  int fd_;
};

// Opens without blocking (O_NONBLOCK: a named pipe with no writer must not hang the open) and
// checks the type and size of what was opened, so no rename between a stat and the open can
// slip a pipe in. Returns the descriptor and the size.
int openChecked(const std::string& path, std::uintmax_t max_bytes, std::string_view kind,
                std::uintmax_t& size) {
  if (path.empty()) throw InputFileError("\"\"", "an empty path, expected " + std::string(kind));
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) {
    const int error = errno;
    throw InputFileError(path, std::string("cannot open file: ") + std::strerror(error) +
                                   "; expected " + std::string(kind));
  }
  Descriptor guard(fd);
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    throw InputFileError(path, std::string("cannot read: ") + std::strerror(errno));
  }
  if (!S_ISREG(st.st_mode)) {
    throw InputFileError(path, std::string(fileTypeName(st.st_mode)) + ", expected " +
                                   std::string(kind) + " (a regular file)");
  }
  size = static_cast<std::uintmax_t>(st.st_size);
  if (size > max_bytes) {
    throw InputFileError(path, sizeText(size) + ", larger than the " + sizeText(max_bytes) + " " +
                                   std::string(kind) + " may hold");
  }
  return guard.release();
}

}  // namespace

std::string readInputFile(const std::string& path, std::uintmax_t max_bytes,
                          std::string_view kind) {
  std::uintmax_t size = 0;
  const Descriptor fd(openChecked(path, max_bytes, kind, size));
  // Regular files never block; clear O_NONBLOCK anyway so a short read is only the end.
  ::fcntl(fd.get(), F_SETFL, ::fcntl(fd.get(), F_GETFL) & ~O_NONBLOCK);
  std::string text;
  text.reserve(static_cast<std::size_t>(size));
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd.get(), buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw InputFileError(path, std::string("cannot read: ") + std::strerror(errno));
    if (n == 0) break;
    text.append(buffer, static_cast<std::size_t>(n));
    // A file that grows while it is read is bounded too.
    if (text.size() > max_bytes) {
      throw InputFileError(
          path, "larger than the " + sizeText(max_bytes) + " " + std::string(kind) + " may hold");
    }
  }
  return text;
}

std::string_view stripUtf8Bom(std::string_view text) {
  if (text.size() >= 3 && static_cast<unsigned char>(text[0]) == 0xEF &&
      static_cast<unsigned char>(text[1]) == 0xBB && static_cast<unsigned char>(text[2]) == 0xBF) {
    text.remove_prefix(3);
  }
  return text;
}

}  // namespace hapticon::core
