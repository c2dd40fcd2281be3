#include "io/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace thermosph {

namespace {

/// Rename `tmp` onto `path` (POSIX rename is atomic). Throws std::runtime_error.
void commit_file(const std::string& tmp, const std::string& path) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot rename " + tmp + " to " + path + ": " + std::strerror(err));
  }
}

}  // namespace

void write_file_atomic(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp";
  // POSIX calls, each checked: a full disk (ENOSPC) or a read-only folder is
  // reported with the file and the reason, the temporary is removed, and the file
  // under the final name is left as it was.
  auto fail = [&](const char* what, int err) {
    std::remove(tmp.c_str());
    throw std::runtime_error(std::string("cannot ") + what + " " + tmp + ": " + std::strerror(err));
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("create", errno);
  const char* data = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t written = ::write(fd, data, left);
    if (written < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      fail("write", err);
    }
    data += written;
    left -= static_cast<std::size_t>(written);
  }
  if (::close(fd) != 0) fail("close", errno);
  commit_file(tmp, path);
}

std::string read_file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void claim_run_outputs(const std::string& dir) {
  std::error_code ec;
  for (const char* name : {"summary.json", "history.csv", "energy.csv", "history.png", "energy.png", "temperature.png"})
    for (const std::string suffix : {"", ".tmp"}) std::filesystem::remove(dir + "/" + name + suffix, ec);
}

}  // namespace thermosph
